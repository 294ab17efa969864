//! CCSDS Orbit Ephemeris Messages (CCSDS 502.0-B-3, OEM version 2.0, KVN format) of the
//! co-simulation's chief and deputy: one header, one metadata block and one ephemeris data block
//! per file, data lines `epoch x y z x_dot y_dot z_dot` in km and km/s.
//!
//! # Frame
//! The plant's ECI is an inertial frame in which the Earth turns about the frame's z-axis by the
//! Earth rotation angle (IAU 2000 ERA from the plant's start epoch, or `greenwich_angle0 +
//! omega_E t` without one), with no precession-nutation and no polar motion. ERA is the angle of
//! the CIO-based transformation GCRS → ITRS = W · R3(ERA) · Q (IERS Conventions 2010, ch. 5); the
//! plant is that with Q = W = I, i.e. the GCRS axes with the celestial intermediate pole taken at
//! the GCRS pole. EME2000 (mean equator and equinox of J2000) goes with the equinox-based
//! Greenwich sidereal time instead of ERA; the two frames differ by the 23 mas frame bias, far
//! below the neglected precession-nutation (the CIP is about 0.15° from the GCRS pole in 2026).
//! So the files say `REF_FRAME = GCRF` and state the approximation in COMMENT lines.
//!
//! # Numbers
//! Epochs: UTC calendar dates from hifitime with nanoseconds. Components: 17 significant digits
//! (`-6.6551234567890123e+03`), which give back the f64 of the km value exactly.

use hifitime::Epoch;
use lorentz_formation::astro::epoch::StartEpoch;
use std::io::Write;

/// The reference frame written (module docs).
pub const REF_FRAME: &str = "GCRF";
/// The centre of the frame.
pub const CENTER_NAME: &str = "EARTH";
/// The time system of every epoch written.
pub const TIME_SYSTEM: &str = "UTC";
/// The OEM version written.
pub const VERSION: &str = "2.0";
/// The ORIGINATOR keyword.
pub const ORIGINATOR: &str = "LORENTZ_FORMATION";

/// The COMMENT lines on the frame (module docs), for the metadata block and the README.
pub fn frame_comments() -> Vec<String> {
    [
        "REF_FRAME GCRF: the plant's ECI is inertial; the Earth turns about its z-axis by the",
        "Earth rotation angle (IAU 2000 ERA when the plant has a start epoch), as the CIO-based",
        "GCRS-to-ITRS rotation W R3(ERA) Q with Q = W = I. Approximation: precession-nutation",
        "(the CIP taken at the GCRS pole, about 0.15 deg off in 2026), polar motion and",
        "UT1 - UTC are neglected; the states are the plant's, not transformed.",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// One object's ephemeris: states (SI: m, m/s) at times (s after `start`).
pub struct Ephemeris<'a> {
    /// OBJECT_NAME.
    pub object_name: &'a str,
    /// OBJECT_ID.
    pub object_id: &'a str,
    /// The run's start epoch (UTC).
    pub start: &'a StartEpoch,
    /// Sample times [s] after the start, increasing.
    pub times: &'a [f64],
    /// Position [m] and velocity [m/s] at each time.
    pub states: &'a [[f64; 6]],
    /// COMMENT lines of the header (after CCSDS_OEM_VERS).
    pub header_comments: &'a [String],
    /// COMMENT lines of the metadata block (after META_START).
    pub meta_comments: &'a [String],
    /// COMMENT lines at the start of the data block.
    pub data_comments: &'a [String],
    /// CREATION_DATE.
    pub created: Epoch,
}

/// `YYYY-MM-DDThh:mm:ss.fffffffff`, the UTC calendar date of `e` (hifitime's).
pub fn epoch_text(e: Epoch) -> String {
    let (y, mo, d, h, mi, s, ns) = e.to_gregorian_utc();
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}.{ns:09}")
}

/// 17 significant digits with a signed two-digit exponent: `1.0000000000000000e+03`.
pub fn real_text(v: f64) -> String {
    let s = format!("{v:.16e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let exp: i32 = exp.parse().expect("Rust's exponent is an integer");
            format!("{mantissa}e{exp:+03}")
        }
        None => s,
    }
}

/// The current time (UTC) for CREATION_DATE.
pub fn now() -> Epoch {
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    Epoch::from_unix_seconds(unix).round(hifitime::Unit::Millisecond * 1)
}

fn comments(w: &mut impl Write, lines: &[String]) -> std::io::Result<()> {
    for l in lines {
        writeln!(w, "COMMENT {l}")?;
    }
    Ok(())
}

/// Writes the KVN OEM of one object. Refuses an empty ephemeris, non-increasing epochs and
/// non-finite components (OEM has no representation of them).
pub fn write(w: &mut impl Write, eph: &Ephemeris) -> Result<(), String> {
    if eph.times.is_empty() || eph.times.len() != eph.states.len() {
        return Err(format!(
            "OEM {}: {} times and {} states (at least one of each, as many of each)",
            eph.object_name,
            eph.times.len(),
            eph.states.len()
        ));
    }
    let epochs: Vec<String> = eph.times.iter().map(|&t| epoch_text(eph.start.at(t))).collect();
    if let Some(k) = (1..epochs.len()).find(|&k| epochs[k] <= epochs[k - 1]) {
        return Err(format!(
            "OEM {}: epoch {} (t = {} s) does not follow {} (t = {} s)",
            eph.object_name,
            epochs[k],
            eph.times[k],
            epochs[k - 1],
            eph.times[k - 1]
        ));
    }
    if let Some(k) = eph.states.iter().position(|x| x.iter().any(|v| !v.is_finite())) {
        return Err(format!("OEM {}: non-finite state at t = {} s", eph.object_name, eph.times[k]));
    }
    let io = |e: std::io::Error| format!("OEM {}: {e}", eph.object_name);
    (|| -> std::io::Result<()> {
        writeln!(w, "CCSDS_OEM_VERS = {VERSION}")?;
        comments(w, eph.header_comments)?;
        writeln!(w, "CREATION_DATE = {}", epoch_text(eph.created))?;
        writeln!(w, "ORIGINATOR = {ORIGINATOR}")?;
        writeln!(w)?;
        writeln!(w, "META_START")?;
        comments(w, eph.meta_comments)?;
        writeln!(w, "OBJECT_NAME = {}", eph.object_name)?;
        writeln!(w, "OBJECT_ID = {}", eph.object_id)?;
        writeln!(w, "CENTER_NAME = {CENTER_NAME}")?;
        writeln!(w, "REF_FRAME = {REF_FRAME}")?;
        writeln!(w, "TIME_SYSTEM = {TIME_SYSTEM}")?;
        writeln!(w, "START_TIME = {}", epochs[0])?;
        writeln!(w, "STOP_TIME = {}", epochs[epochs.len() - 1])?;
        writeln!(w, "META_STOP")?;
        writeln!(w)?;
        comments(w, eph.data_comments)?;
        for (epoch, x) in epochs.iter().zip(eph.states) {
            write!(w, "{epoch}")?;
            for v in x {
                // m, m/s → km, km/s.
                write!(w, " {:>23}", real_text(v / 1000.0))?;
            }
            writeln!(w)?;
        }
        w.flush()
    })()
    .map_err(io)
}

#[cfg(test)]
mod tests {
    // No imports: the benches compile this module with cfg(test) but without the test harness,
    // which drops the #[test] functions and would leave imports unused.

    #[test]
    fn reals_round_trip_with_a_signed_exponent() {
        assert_eq!(super::real_text(1000.0), "1.0000000000000000e+03");
        assert_eq!(super::real_text(-1.5e-5), "-1.5000000000000000e-05");
        assert_eq!(super::real_text(0.0), "0.0000000000000000e+00");
        for v in [6_655.123_456_789_012_f64, -7.123_456_789_012_345e-3, 1.0 / 3.0, 4.2e120] {
            assert_eq!(super::real_text(v).parse::<f64>().unwrap(), v);
        }
    }

    #[test]
    fn epochs_carry_nanoseconds() {
        let s = lorentz_formation::astro::epoch::StartEpoch::parse("2026-01-01T00:00:00").unwrap();
        assert_eq!(super::epoch_text(s.at(0.0)), "2026-01-01T00:00:00.000000000");
        assert_eq!(super::epoch_text(s.at(86_400.25)), "2026-01-02T00:00:00.250000000");
    }
}
