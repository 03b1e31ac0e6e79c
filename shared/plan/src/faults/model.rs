//! The typed fault: what a checked entry asks for, in SI units and enums.

/// What a fault acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultTarget {
    /// Messages of `topic`; all subscribers, or only `subscriber`.
    Topic {
        topic: &'static str,
        subscriber: Option<&'static str>,
    },
    /// The IMU model of the sensor service.
    Imu,
    /// A service process.
    Service(&'static str),
}

/// Sensor-frame axes a sensor-level fault acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuAxis {
    X,
    Y,
    Z,
    All,
}

impl ImuAxis {
    /// Whether S axis `i` (0..3) is affected.
    pub fn includes(self, i: usize) -> bool {
        match self {
            ImuAxis::X => i == 0,
            ImuAxis::Y => i == 1,
            ImuAxis::Z => i == 2,
            ImuAxis::All => i < 3,
        }
    }
}

/// The IMU's two sensor triads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuSensor {
    Gyro,
    Accel,
}

/// How long a `delay` holds a message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DelayBy {
    /// Until this many later messages have arrived.
    Samples(u32),
    /// Until a message this much later in mission time arrives (ms).
    Ms(f64),
}

/// Size of a `spike`, in the field's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpikeSize {
    /// ± this (sign drawn per event).
    Magnitude(f64),
    /// A zero-mean Gaussian draw of this 1σ.
    Sigma(f64),
}

/// A bias step, in edge units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BiasStep {
    GyroDegph(f64),
    AccelUg(f64),
}

/// Where a `stuck` axis sticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StuckAt {
    /// The axis's last output rate before the window.
    Last,
    /// This gyro rate (deg/s).
    GyroDegps(f64),
    /// This specific force (m/s²).
    AccelMps2(f64),
}

/// A checked fault kind with its parameters (units in the names, edge units as written).
#[derive(Debug, Clone, PartialEq)]
pub enum FaultKind {
    Drop {
        p: f64,
        burst: u32,
    },
    Delay(DelayBy),
    Duplicate {
        p: f64,
    },
    Reorder {
        p: f64,
        depth: u32,
    },
    Corrupt {
        p: f64,
        bits: u32,
    },
    Freeze {
        p: f64,
        duration_s: f64,
    },
    Nan {
        p: f64,
        field: Option<String>,
        inf: bool,
    },
    Spike {
        p: f64,
        field: Option<String>,
        size: SpikeSize,
    },
    BiasStep {
        axis: ImuAxis,
        step: BiasStep,
    },
    Stuck {
        axis: ImuAxis,
        sensor: ImuSensor,
        at: StuckAt,
    },
    Saturation {
        gyro_degps: Option<f64>,
        accel_mps2: Option<f64>,
    },
    ScaleStep {
        axis: ImuAxis,
        sensor: ImuSensor,
        ppm: f64,
    },
    Kill {
        at_s: f64,
        restart: bool,
        restart_after_s: f64,
    },
}

impl FaultKind {
    /// The kind's name as written (`drop`, `bias_step`, …).
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Drop { .. } => "drop",
            FaultKind::Delay(_) => "delay",
            FaultKind::Duplicate { .. } => "duplicate",
            FaultKind::Reorder { .. } => "reorder",
            FaultKind::Corrupt { .. } => "corrupt",
            FaultKind::Freeze { .. } => "freeze",
            FaultKind::Nan { .. } => "nan",
            FaultKind::Spike { .. } => "spike",
            FaultKind::BiasStep { .. } => "bias_step",
            FaultKind::Stuck { .. } => "stuck",
            FaultKind::Saturation { .. } => "saturation",
            FaultKind::ScaleStep { .. } => "scale_step",
            FaultKind::Kill { .. } => "kill",
        }
    }
}

/// A checked fault.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub target: FaultTarget,
    pub kind: FaultKind,
    /// Window, mission time (s): active for `start_s <= t < end_s`; `end_s` is
    /// `f64::INFINITY` when not given. For `kill`: 0 and infinity (it uses `at_s`).
    pub start_s: f64,
    pub end_s: f64,
    /// Most events over the run (`count`); `None` = unlimited.
    pub max_events: Option<u64>,
}
