//! Every topic of the padnav bus, declared once: id, name, payload fields (units and
//! descriptions), rate, who publishes, who subscribes, how it is delivered. The topology,
//! the field schema, the recording's topic table, the CCSDS/XTCE definition, the CSV
//! decoder and the configuration's topic names all come from this table.
//!
//! Adding a topic is one entry here plus its publisher's and its subscribers' logic.
//!
//! Conventions: units in the field names (`_rad`, `_mps`, `_ns`, …) and in `unit`; frames in
//! the names: `_b` body, `_s` sensor, `_n` local NED of the launch site, `_e` WGS-84 ECEF.
//! Matrices are row-major `[[row0], [row1], [row2]]`. Every payload starts with the common
//! [`crate::Header`].

// the derive macro names the trait unqualified
use iceoryx2::prelude::ZeroCopySend;

topics! {
    /// One 100 Hz IMU output: cumulative AF-converter pulse counts since power-on, per axis
    /// of the sensor frame S. Consumers difference consecutive samples; a lost message
    /// therefore loses time resolution, never integrated angle or velocity.
    topic ImuSamples = 1, "imu/samples" {
        rate: "100 Hz",
        publishers: [Sensor],
        subscribers: [Alignment, Navigation, Telemetry],
        delivery: Data,
        batched: true,
        catchup: true,
    }
    payload ImuSample("padnav::ImuSample") {
        /// Cumulative gyro pulses since power-on per sensor axis: floor(angle / pulse weight).
        gyro_counts: [i64; 3], unit "count";
        /// Cumulative accelerometer pulses since power-on per sensor axis: floor(velocity /
        /// pulse weight).
        accel_counts: [i64; 3], unit "count";
        /// Gyro pulse weight (rad per pulse); 2 arcsec on Naro-1.
        gyro_quantum_rad: f64, unit "rad";
        /// Accelerometer pulse weight (m/s per pulse); 1.7 mm/s on Naro-1.
        accel_quantum_mps: f64, unit "m/s";
    }

    /// Optical (theodolite) measurement of the vehicle's azimuth on the pad.
    topic OpticalAzimuth = 2, "optical/azimuth" {
        rate: "1 Hz on the pad",
        publishers: [Sensor],
        subscribers: [Alignment, Telemetry],
        delivery: Data,
        batched: false,
        catchup: false,
    }
    payload OpticalAzimuth("padnav::OpticalAzimuth") {
        /// Theodolite-measured yaw of the body in local NED.
        yaw_rad: f64, unit "rad";
        /// 1-sigma of the azimuth measurement.
        sigma_rad: f64, unit "rad";
    }

    /// Simulation truth at an IMU sample time (simulation only; never read by the flight
    /// software).
    topic SimTruth = 3, "sim/truth" {
        rate: "100 Hz (simulation only)",
        publishers: [Sensor],
        subscribers: [Telemetry],
        delivery: Data,
        batched: true,
        catchup: false,
    }
    payload Truth("padnav::Truth") {
        /// True IMU position in ECEF.
        r_e_m: [f64; 3], unit "m";
        /// True Earth-relative velocity in ECEF.
        v_e_mps: [f64; 3], unit "m/s";
        /// True body-to-ECEF direction cosine matrix C_B^E, row-major.
        c_b_e: [[f64; 3]; 3], unit "";
        /// True geodetic latitude.
        lat_rad: f64, unit "rad";
        /// True longitude.
        lon_rad: f64, unit "rad";
        /// True height above the WGS-84 ellipsoid.
        h_m: f64, unit "m";
        /// True Earth-relative velocity in the local NED of the true position.
        v_ned_mps: [f64; 3], unit "m/s";
        /// True 3-2-1 Euler angles (roll, pitch, yaw) of the body in local NED.
        rpy_rad: [f64; 3], unit "rad";
        /// True specific force in the body frame at the sample time.
        f_b_mps2: [f64; 3], unit "m/s^2";
    }

    /// The alignment's state, every sample on the pad.
    topic AlignState = 4, "align/state" {
        rate: "100 Hz on the pad",
        publishers: [Alignment],
        subscribers: [Telemetry],
        delivery: Data,
        batched: true,
        catchup: false,
    }
    payload AlignState("padnav::AlignState") {
        /// Alignment phase.
        phase: u32, unit "", values AlignPhase;
        /// Fine-alignment filter.
        filter: u32, unit "", values FilterId;
        /// Estimated body-to-NED direction cosine matrix C_B^N, row-major.
        c_b_n: [[f64; 3]; 3], unit "";
        /// 3-2-1 Euler angles (roll, pitch, yaw) of the estimate.
        rpy_rad: [f64; 3], unit "rad";
        /// Gyro bias estimate in the body frame.
        bias_gyro_b_radps: [f64; 3], unit "rad/s";
        /// Accelerometer bias estimate in the body frame (horizontal components unobservable,
        /// 0).
        bias_accel_b_mps2: [f64; 3], unit "m/s^2";
        /// Vertical accelerometer bias estimate (along the sense of the vertical specific
        /// force).
        bias_accel_vertical_mps2: f64, unit "m/s^2";
        /// Vertical velocity estimate, down positive.
        vz_mps: f64, unit "m/s";
        /// Filtered attitude error e_f driving the loop, in NED.
        err_filtered_rad: [f64; 3], unit "rad";
        /// IMU samples consumed since power-on.
        samples_used: u64, unit "count";
        /// IMU samples rejected (corrupt, implausible, stale).
        samples_rejected: u64, unit "count";
    }

    /// The alignment's frozen state at the liftoff sample: what the navigation starts from.
    /// `header.sample_seq` is the IMU sample the state is valid at (end of that sample's
    /// interval); the navigation integrates every sample after it.
    topic AlignHandoff = 5, "align/handoff" {
        rate: "once, at liftoff",
        publishers: [Alignment],
        subscribers: [Navigation, Telemetry],
        delivery: Event,
        batched: false,
        catchup: false,
    }
    payload AlignHandoff("padnav::AlignHandoff") {
        /// Filter that produced the handoff.
        filter: u32, unit "", values FilterId;
        /// How liftoff became known.
        liftoff_source: u32, unit "", values LiftoffSource;
        /// Estimated body-to-NED direction cosine matrix C_B^N at liftoff, row-major.
        c_b_n: [[f64; 3]; 3], unit "";
        /// Gyro bias estimate in the body frame.
        bias_gyro_b_radps: [f64; 3], unit "rad/s";
        /// Accelerometer bias estimate in the body frame (horizontal components 0:
        /// unobservable).
        bias_accel_b_mps2: [f64; 3], unit "m/s^2";
        /// Vertical accelerometer bias estimate.
        bias_accel_vertical_mps2: f64, unit "m/s^2";
        /// Pad survey geodetic latitude.
        lat_rad: f64, unit "rad";
        /// Pad survey longitude.
        lon_rad: f64, unit "rad";
        /// Pad survey height above the WGS-84 ellipsoid.
        h_m: f64, unit "m";
        /// 1-sigma tilt error relative to the accelerometers' level (the larger horizontal
        /// axis): how well the estimate sits on its reference. The unobservable horizontal
        /// accelerometer biases' tilt is in p_att_rad2, correlated with p_ba_m2ps4.
        tilt_sigma_rad: f64, unit "rad";
        /// 1-sigma azimuth error, the theodolite's error included (counted once).
        yaw_sigma_rad: f64, unit "rad";
        /// Last vertical velocity estimate magnitude.
        vz_mps: f64, unit "m/s";
        /// Last filtered attitude error magnitude.
        residual_rad: f64, unit "rad";
        /// Covariance of the attitude error e in NED (estimated - true: C_est = (I + [e x])
        /// C_true), row-major; with the next five blocks the covariance of [e, gyro bias error,
        /// accelerometer bias error] (bias errors estimated - true, body frame).
        p_att_rad2: [[f64; 3]; 3], unit "rad^2";
        /// Cross-covariance of the attitude error (NED, rows) and the gyro bias error (body,
        /// columns).
        p_att_bg_rad2ps: [[f64; 3]; 3], unit "rad^2/s";
        /// Covariance of the gyro bias error in the body frame.
        p_bg_rad2ps2: [[f64; 3]; 3], unit "rad^2/s^2";
        /// Cross-covariance of the attitude error (NED, rows) and the accelerometer bias error
        /// (body, columns).
        p_att_ba_radmps2: [[f64; 3]; 3], unit "rad m/s^2";
        /// Cross-covariance of the gyro bias error (rows) and the accelerometer bias error
        /// (columns), body frame.
        p_bg_ba_radmps3: [[f64; 3]; 3], unit "rad m/s^3";
        /// Covariance of the accelerometer bias error in the body frame.
        p_ba_m2ps4: [[f64; 3]; 3], unit "m^2/s^4";
        /// Cumulative gyro pulses of the handoff's own IMU sample (`header.sample_seq`): the
        /// navigation references its count decoder there even when that sample never
        /// reached it, so a lost handoff sample costs no increment.
        imu_gyro_counts: [i64; 3], unit "count";
        /// Cumulative accelerometer pulses of the handoff's own IMU sample.
        imu_accel_counts: [i64; 3], unit "count";
        /// Gyro pulse weight of that sample (0: no counts carried).
        imu_gyro_quantum_rad: f64, unit "rad";
        /// Accelerometer pulse weight of that sample (0: no counts carried).
        imu_accel_quantum_mps: f64, unit "m/s";
    }

    /// Navigation state, every sample in flight.
    topic NavState = 6, "nav/state" {
        rate: "100 Hz in flight",
        publishers: [Navigation],
        subscribers: [Telemetry],
        delivery: Data,
        batched: true,
        catchup: false,
    }
    payload NavState("padnav::NavState") {
        /// Navigated position in ECEF.
        r_e_m: [f64; 3], unit "m";
        /// Navigated Earth-relative velocity in ECEF.
        v_e_mps: [f64; 3], unit "m/s";
        /// Navigated body-to-ECEF direction cosine matrix C_B^E, row-major.
        c_b_e: [[f64; 3]; 3], unit "";
        /// Navigated geodetic latitude.
        lat_rad: f64, unit "rad";
        /// Navigated longitude.
        lon_rad: f64, unit "rad";
        /// Navigated height above the WGS-84 ellipsoid.
        h_m: f64, unit "m";
        /// Navigated Earth-relative velocity in the local NED of the navigated position.
        v_ned_mps: [f64; 3], unit "m/s";
        /// Navigated 3-2-1 Euler angles (roll, pitch, yaw) of the body in local NED.
        rpy_rad: [f64; 3], unit "rad";
        /// IMU samples integrated since the handoff.
        samples_integrated: u64, unit "count";
        /// IMU samples missing (gaps bridged by the cumulative counts).
        samples_missing: u64, unit "count";
        /// Claimed 1-sigma of the position error (north, east, down of the navigated
        /// position), from the navigation's error covariance grown from the handoff's and
        /// the IMU datasheet (updated every 0.1 s); infinite when unknown.
        pos_sigma_ned_m: [f64; 3], unit "m";
        /// Claimed 1-sigma of the velocity error, north, east, down; infinite when unknown.
        vel_sigma_ned_mps: [f64; 3], unit "m/s";
        /// Claimed 1-sigma of the attitude error vector about north, east, down; infinite
        /// when unknown.
        att_sigma_ned_rad: [f64; 3], unit "rad";
    }

    /// Liveness of a service, 10 Hz.
    topic HealthHeartbeat = 7, "health/heartbeat" {
        rate: "10 Hz per service",
        publishers: [Sensor, Alignment, Navigation, Telemetry],
        subscribers: [Flightctl, Telemetry],
        delivery: Heartbeat,
        batched: false,
        catchup: false,
    }
    payload Heartbeat("padnav::Heartbeat") {
        /// The service that beats.
        service: u32, unit "", values ServiceId;
        /// Where the service is in its life.
        state: u32, unit "", values HeartbeatState;
        /// Last IMU sample processed.
        last_sample_seq: u64, unit "";
        /// Process id.
        pid: u64, unit "";
        /// The build's version, packed: major × 1,000,000 + minor × 1,000 + patch.
        build_version: u64, unit "";
        /// The build's hash (of its sources); flightctl refuses a child of another build.
        build_hash: u64, unit "";
        /// Alignment's beats: the horizontal filtered attitude error |e_f| of its last state,
        /// for an operator's live display; 0 in the other services' beats and before the
        /// first state.
        align_ef_horizontal_rad: f64, unit "rad";
        /// Alignment's beats: the vertical velocity estimate of its last state (down
        /// positive); 0 in the other services' beats.
        align_vz_mps: f64, unit "m/s";
        /// Navigation's beats: the height above the WGS-84 ellipsoid of its last state; 0 in
        /// the other services' beats and before the first state.
        nav_h_m: f64, unit "m";
        /// Navigation's beats: the speed relative to the Earth of its last state; 0 in the
        /// other services' beats.
        nav_speed_mps: f64, unit "m/s";
    }

    /// A sequence event (countdown, liftoff, staging) or a fault detection. A detection
    /// (kind 20 and above) names the topic it was seen on and carries the detecting
    /// service's running count of that kind on that topic, so the last event of each
    /// (source, kind, topic) is the total and a lost event shows as a jump in `count`.
    topic SequenceEvents = 8, "sequence/events" {
        rate: "on event",
        publishers: [Sensor, Alignment, Navigation, Flightctl],
        subscribers: [Flightctl, Telemetry],
        delivery: Event,
        batched: false,
        catchup: false,
    }
    payload SequenceEvent("padnav::SequenceEvent") {
        /// Event kind.
        kind: u32, unit "", values EventKind;
        /// The service that reports it.
        source: u32, unit "", values ServiceId;
        /// The topic a detection was seen on; 0 for sequence events and process detections.
        topic: u32, unit "", values Topic;
        /// Severity.
        severity: u32, unit "", values Severity;
        /// Event-specific value: the sample number; for a gap its length in samples; for a
        /// restart the attempt; for degraded navigation the gap in samples.
        value: f64, unit "";
        /// Detections: this source's running count of this kind on this topic, this one
        /// included.
        count: u64, unit "count";
    }

    /// A command to the services: from flightctl (the sequence, and the ground's
    /// telecommands it checked and routed, `source` = ground), or from an operator's tool
    /// (`padnav faults switch`) while the run goes on.
    topic ControlCommand = 9, "control/command" {
        rate: "on command",
        publishers: [Flightctl],
        subscribers: [Sensor, Alignment, Navigation, Telemetry],
        delivery: Command,
        batched: false,
        catchup: false,
    }
    payload ControlCommand("padnav::ControlCommand") {
        /// Command kind.
        kind: u32, unit "", values CommandKind;
        /// Target service (all = every service).
        target: u32, unit "", values ServiceId;
        /// Command argument (e.g. the liftoff sample number, a fault index).
        arg: u64, unit "";
        /// Sender: flightctl, an operator's tool or the ground; each publisher numbers its
        /// commands in `header.seq` on its own.
        source: u32, unit "", values ServiceId;
        /// Zero.
        _reserved: u32, unit "";
        /// Real-valued arguments: a ground azimuth's yaw (rad) and its 1σ (rad); 0 otherwise.
        values: [f64; 2], unit "rad";
    }

    /// Every telecommand the uplink received, as flightctl checked it: accepted (and routed
    /// onto `control/command`) or rejected with its reason, and the uplink's running counts.
    topic UplinkTelecommand = 10, "uplink/telecommand" {
        rate: "on telecommand",
        publishers: [Flightctl],
        subscribers: [Telemetry],
        delivery: Event,
        batched: false,
        catchup: false,
    }
    payload TelecommandAck("padnav::TelecommandAck") {
        /// APID of the telecommand as received (0 when the datagram holds no header).
        apid: u32, unit "";
        /// Its 14-bit packet sequence count as received.
        seq_count: u32, unit "";
        /// The command it asked for (unreadable when rejected before its code was read).
        command: u32, unit "", values TelecommandCode;
        /// Accepted, or why it was rejected.
        result: u32, unit "", values TelecommandResult;
        /// Length of the datagram.
        length_octets: u32, unit "octet";
        /// Fault on/off: the fault's index in the run's `[[faults]]` as received; 0 otherwise.
        fault_index: u32, unit "";
        /// Optical azimuth: the yaw of the body in local NED as received; 0 otherwise.
        azimuth_rad: f64, unit "rad";
        /// Optical azimuth: its 1σ as received; 0 otherwise.
        azimuth_sigma_rad: f64, unit "rad";
        /// Countdown: the liftoff sample it holds before, or the one it arms; 0 otherwise.
        liftoff_sample: u64, unit "";
        /// Telecommands accepted so far, this one included.
        accepted: u64, unit "count";
        /// Telecommands rejected so far, for any reason, this one included.
        rejected: u64, unit "count";
        /// Rejected for a bad CRC so far.
        rejected_bad_crc: u64, unit "count";
        /// Rejected for an unknown APID so far.
        rejected_unknown_apid: u64, unit "count";
        /// Rejected for a bad length so far.
        rejected_bad_length: u64, unit "count";
        /// Rejected for an argument out of range so far.
        rejected_out_of_range: u64, unit "count";
        /// Rejected as not allowed in the run's phase or mode so far.
        rejected_not_allowed_now: u64, unit "count";
        /// Rejected for an unknown function code so far.
        rejected_unknown_command: u64, unit "count";
        /// Rejected for a bad primary header (version, type, flags) so far.
        rejected_bad_header: u64, unit "count";
    }

    /// Who this run is, for a ground station to tell runs apart: at the start and every
    /// 10 s.
    topic RunIdentity = 11, "run/identity" {
        rate: "at the start, then 0.1 Hz",
        publishers: [Flightctl],
        subscribers: [Telemetry],
        delivery: Event,
        batched: false,
        catchup: false,
    }
    payload RunIdentity("padnav::RunIdentity") {
        /// FNV-1a 64 of the run id (the run folder's name, `run-<pid>-<n>-<µs>`).
        run_id_fnv64: u64, unit "";
        /// FNV-1a 64 of the resolved scenario as the run folder's `scenario.toml` holds it.
        scenario_fnv64: u64, unit "";
        /// padnav's version: major, minor, patch.
        version: [u32; 3], unit "";
        /// Mode of time.
        mode: u32, unit "", values RunMode;
        /// Seed of every random draw of the run.
        seed: u64, unit "";
        /// The IMU rate.
        imu_rate_hz: f64, unit "Hz";
        /// The liftoff sample the countdown has armed (0 while a hold disarms it).
        liftoff_sample: u64, unit "";
        /// UDP port the uplink listens on (0: no uplink).
        uplink_port: u32, unit "";
        /// Process id of flightctl.
        flightctl_pid: u32, unit "";
    }

    /// How the packets' time codes relate to UTC: at the start and every 10 s.
    topic TimeCorrelation = 12, "time/correlation" {
        rate: "at the start, then 0.1 Hz",
        publishers: [Flightctl],
        subscribers: [Telemetry],
        delivery: Event,
        batched: false,
        catchup: false,
    }
    payload TimeCorrelation("padnav::TimeCorrelation") {
        /// UTC of mission time 0 (sample 0, power-on), ns since 1970-01-01T00:00:00Z (POSIX,
        /// leap seconds not counted): `[time] utc_start`.
        utc_start_unix_ns: i64, unit "ns";
        /// TAI − UTC over the run: `[time] tai_minus_utc_s`.
        tai_minus_utc_s: i64, unit "s";
        /// The secondary header's time at mission time 0: TAI seconds since 1958-01-01.
        cuc_epoch_s: f64, unit "s";
        /// P-field of the secondary header's CUC (implicit, not in the packets): 0x1E.
        cuc_p_field: u32, unit "";
        /// Octets of the CUC's coarse and fine time, 4 and 2, as one number 42.
        cuc_octets: u32, unit "";
        /// The wall clock (UTC, ns since 1970, `CLOCK_REALTIME`) when this message was made,
        /// at flightctl's view of the mission time in `header.t_sample_ns` (the sensor's last
        /// heartbeat, within 0.1 s): in real time, how far the mission's clock is from UTC.
        wall_utc_unix_ns: i64, unit "ns";
    }

    /// A GPS receiver's navigation solution (the flight test's reference, the paper's
    /// Figs. 17–20): position and velocity of the antenna in ECEF, geodetic and NED, with
    /// the receiver's own 1σ. The navigation does not use it (the paper's INS flies
    /// unaided). `header.sample_seq` is the IMU sample of the fix epoch (at or before
    /// `t_fix_ns`); the message is published `[gps] latency_s` later.
    topic GpsFix = 13, "gps/fix" {
        rate: "1-10 Hz ([gps] rate_hz), from power-on",
        publishers: [Sensor],
        subscribers: [Telemetry],
        delivery: Data,
        batched: false,
        catchup: false,
    }
    payload GpsFix("padnav::GpsFix") {
        /// Mission time of the fix epoch (ns since sensor power-on): the instant the position
        /// and velocity are valid at.
        t_fix_ns: i64, unit "ns";
        /// Fix quality (no fix during an outage).
        quality: u32, unit "", values GpsFixQuality;
        /// Satellites used in the solution (0 without a fix).
        satellites: u32, unit "count";
        /// Antenna position in ECEF (WGS-84).
        r_e_m: [f64; 3], unit "m";
        /// Geodetic latitude of the fix.
        lat_rad: f64, unit "rad";
        /// Longitude of the fix.
        lon_rad: f64, unit "rad";
        /// Height of the fix above the WGS-84 ellipsoid.
        h_m: f64, unit "m";
        /// Earth-relative velocity in ECEF.
        v_e_mps: [f64; 3], unit "m/s";
        /// Earth-relative velocity in the local NED of the fix position.
        v_ned_mps: [f64; 3], unit "m/s";
        /// The receiver's 1σ of its position error, north, east, down (infinite without a
        /// fix).
        pos_sigma_ned_m: [f64; 3], unit "m";
        /// The receiver's 1σ of its velocity error, north, east, down (infinite without a
        /// fix).
        vel_sigma_ned_mps: [f64; 3], unit "m/s";
    }
}
