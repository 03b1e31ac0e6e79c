//! What a chain run leaves, and its outcome decoded from the recording.

use nalgebra::{Matrix3, Vector3};
use padnav_messages::{AlignHandoff, NavState, Truth};
use padnav_sensor::truth::TruthState;
use padnav_telemetry::accounting::Accounting;
use padnav_telemetry::record::Recording;
use std::collections::HashMap;
use std::path::PathBuf;

/// What a chain run leaves.
pub struct ChainRun {
    pub dir: PathBuf,
    pub wall_s: f64,
    pub timings: crate::flightctl::Timings,
    pub recording: Recording,
}

/// Everything the outcome needs, decoded from a recording.
pub struct Outcome {
    pub handoff: Option<AlignHandoff>,
    /// nav/state by IMU sample, in order.
    pub nav: Vec<NavState>,
    /// sim/truth by IMU sample.
    pub truth: HashMap<u64, Truth>,
    pub events: Vec<padnav_messages::SequenceEvent>,
    pub accounting: Accounting,
}

pub fn decode(rec: &Recording) -> Outcome {
    let mut o = Outcome {
        handoff: None,
        nav: Vec::new(),
        truth: HashMap::new(),
        events: Vec::new(),
        accounting: Accounting::new(),
    };
    for r in &rec.records {
        let Some(topic) = padnav_telemetry::record::topic_of(r.topic) else {
            continue;
        };
        if let Some(h) = r.decode::<AlignHandoff>() {
            o.handoff = Some(h);
        }
        if let Some(n) = r.decode::<NavState>() {
            o.nav.push(n);
        }
        if let Some(e) = r.decode::<padnav_messages::SequenceEvent>() {
            o.events.push(e);
        }
        if let Some(t) = r.decode::<Truth>() {
            o.truth.insert(t.header.sample_seq, t);
        }
        o.accounting.push_raw(topic, &r.payload);
    }
    o
}

pub fn truth_state(t: &Truth) -> TruthState {
    TruthState {
        t_s: t.header.t_sample_ns as f64 * 1e-9,
        r_e_m: Vector3::from(t.r_e_m),
        v_e_mps: Vector3::from(t.v_e_mps),
        a_e_mps2: Vector3::zeros(),
        c_b_e: Matrix3::from_fn(|i, j| t.c_b_e[i][j]),
        f_b_mps2: Vector3::from(t.f_b_mps2),
    }
}
