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

/// One object's ephemeris header: what the metadata says, and the span [t_first, t_last] (s after
/// `start`) its data lines will cover.
pub struct Ephemeris<'a> {
    /// OBJECT_NAME.
    pub object_name: &'a str,
    /// OBJECT_ID.
    pub object_id: &'a str,
    /// The run's start epoch (UTC).
    pub start: &'a StartEpoch,
    /// Time of the first state [s] after the start (START_TIME).
    pub t_first: f64,
    /// Time of the last state [s] after the start (STOP_TIME).
    pub t_last: f64,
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

/// A KVN OEM of one object written as states come (streamed: nothing is kept but the last
/// epoch). Refuses non-increasing epochs, non-finite components (OEM has no representation of
/// them), and, at [`OemWriter::finish`], an ephemeris that is empty or does not end at STOP_TIME.
pub struct OemWriter<W: Write> {
    w: W,
    name: String,
    start: StartEpoch,
    first: String,
    stop: String,
    last: Option<String>,
}

impl<W: Write> OemWriter<W> {
    /// Writes the header, the metadata and the data block's comments.
    pub fn new(mut w: W, eph: &Ephemeris) -> Result<Self, String> {
        let first = epoch_text(eph.start.at(eph.t_first));
        let stop = epoch_text(eph.start.at(eph.t_last));
        if stop < first {
            return Err(format!("OEM {}: STOP_TIME {stop} precedes START_TIME {first}", eph.object_name));
        }
        (|| -> std::io::Result<()> {
            writeln!(w, "CCSDS_OEM_VERS = {VERSION}")?;
            comments(&mut w, eph.header_comments)?;
            writeln!(w, "CREATION_DATE = {}", epoch_text(eph.created))?;
            writeln!(w, "ORIGINATOR = {ORIGINATOR}")?;
            writeln!(w)?;
            writeln!(w, "META_START")?;
            comments(&mut w, eph.meta_comments)?;
            writeln!(w, "OBJECT_NAME = {}", eph.object_name)?;
            writeln!(w, "OBJECT_ID = {}", eph.object_id)?;
            writeln!(w, "CENTER_NAME = {CENTER_NAME}")?;
            writeln!(w, "REF_FRAME = {REF_FRAME}")?;
            writeln!(w, "TIME_SYSTEM = {TIME_SYSTEM}")?;
            writeln!(w, "START_TIME = {first}")?;
            writeln!(w, "STOP_TIME = {stop}")?;
            writeln!(w, "META_STOP")?;
            writeln!(w)?;
            comments(&mut w, eph.data_comments)
        })()
        .map_err(|e| format!("OEM {}: {e}", eph.object_name))?;
        Ok(OemWriter { w, name: eph.object_name.to_string(), start: *eph.start, first, stop, last: None })
    }

    /// Writes the state x = (r [m], v [m/s]) at t [s] after the start, in km and km/s.
    pub fn state(&mut self, t: f64, x: &[f64]) -> Result<(), String> {
        let epoch = epoch_text(self.start.at(t));
        let name = &self.name;
        match &self.last {
            None if epoch != self.first => {
                return Err(format!("OEM {name}: the first epoch {epoch} is not START_TIME {}", self.first));
            }
            Some(last) if epoch <= *last => {
                return Err(format!("OEM {name}: epoch {epoch} (t = {t} s) does not follow {last}"));
            }
            _ => {}
        }
        if x.len() != 6 || x.iter().any(|v| !v.is_finite()) {
            return Err(format!("OEM {name}: the state at t = {t} s must be six finite numbers, not {x:?}"));
        }
        (|| -> std::io::Result<()> {
            write!(self.w, "{epoch}")?;
            for v in x {
                // m, m/s → km, km/s.
                write!(self.w, " {:>23}", real_text(v / 1000.0))?;
            }
            writeln!(self.w)
        })()
        .map_err(|e| format!("OEM {name}: {e}"))?;
        self.last = Some(epoch);
        Ok(())
    }

    /// Checks that the data ended at STOP_TIME and flushes.
    pub fn finish(mut self) -> Result<(), String> {
        if self.last.as_deref() != Some(self.stop.as_str()) {
            return Err(format!(
                "OEM {}: the data end at {:?}, not at STOP_TIME {}",
                self.name, self.last, self.stop
            ));
        }
        self.w.flush().map_err(|e| format!("OEM {}: {e}", self.name))
    }
}

#[cfg(test)]
mod tests {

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
