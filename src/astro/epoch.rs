//! Absolute time: the UTC start epoch of a run, the Earth rotation angle and the decimal year at
//! start + t, with `hifitime` for the calendar.
//!
//! # Input
//! A start epoch is given as either
//! * an ISO 8601 calendar date and time, read by hifitime's `Epoch::from_gregorian_str`:
//!   `2025-03-20T12:00:00Z`, `2025-03-20T12:00:00.25`, `2025-03-20 12:00:00 UTC`,
//!   `2025-03-20T14:00:00+02:00`, `2025-03-20` (midnight). Without a zone it is UTC; a UTC offset
//!   is applied; a hifitime time-scale name instead of the zone (`TAI`, `TT`, `GPST`, …) is
//!   honoured and the epoch converted to UTC. Invalid dates (`2025-02-30`) are refused, and so is
//!   a zone after minutes without seconds (`12:00Z`; `12:00` alone is read).
//! * or a Julian date in UTC, as the text `JD 2460755.0` (an optional trailing `UTC` is allowed,
//!   no other time scale), or as a number ([`StartEpoch::from_julian_date_utc`]). A Julian date
//!   in an f64 resolves about 40 µs.
//!
//! # Time after the start
//! The run time t [s] counts elapsed seconds from the start epoch. Both outputs take UT1 ≈ UTC
//! (|UT1 − UTC| < 0.9 s, i.e. an Earth rotation angle error below 6.6e-5 rad, ignored) and
//! advance the start by t on the UTC (= UT1) day count, ignoring any leap second inside the run
//! (UT1 has none; the calendar error is at most a second).
//!
//! * The Earth rotation angle is IAU 2000's ERA (IERS Conventions 2010, eq. 5.15; SOFA `iauEra00`):
//!   θ = 2π (0.7790572732640 + 1.00273781191135448 D_U), D_U = JD(UT1) − 2451545.0, in [0, 2π).
//!   D_U is kept as whole days plus seconds so that the fraction of a turn keeps its precision.
//! * The decimal year is the UTC calendar year plus the elapsed fraction of that year
//!   (365 or 366 days), the argument of the IGRF coefficient interpolation.

use hifitime::{Epoch, TimeScale, Unit};
use std::f64::consts::TAU;
use std::fmt;

/// Julian date of J2000.0 (2000-01-01T12:00:00, here in UT1 ≈ UTC).
pub const JD_J2000: f64 = 2_451_545.0;
/// ERA at J2000.0 [turns] (IAU 2000).
const ERA_J2000: f64 = 0.779_057_273_264_0;
/// ERA rate less one turn per day [turns per UT1 day] (IAU 2000).
const ERA_EXCESS_RATE: f64 = 0.002_737_811_911_354_48;
/// ERA rate [rad/s] = 2π · 1.00273781191135448 / 86400 s.
pub const ERA_RATE: f64 = TAU * (1.0 + ERA_EXCESS_RATE) / 86_400.0;
/// Largest |JD − 2451545| accepted [days] (±27,000 years; hifitime spans far more).
const MAX_DAYS_FROM_J2000: f64 = 1.0e7;
const SECONDS_PER_DAY: f64 = 86_400.0;
const NS_PER_DAY: i128 = 86_400_000_000_000;

/// Why a start epoch was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum EpochError {
    /// The text is neither an ISO 8601 date and time nor `JD <number>`.
    Parse {
        /// The text given.
        input: String,
        /// What was wrong with it.
        reason: String,
    },
    /// The Julian date is not finite or beyond ±1e7 days of J2000.0.
    JulianDateOutOfRange {
        /// The Julian date given.
        jd: f64,
    },
}

impl fmt::Display for EpochError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parse { input, reason } => write!(
                f,
                "start epoch {input:?} is neither an ISO 8601 date and time (e.g. 2025-03-20T12:00:00Z) \
                 nor a Julian date in UTC (e.g. JD 2460755.0): {reason}"
            ),
            Self::JulianDateOutOfRange { jd } => {
                write!(f, "Julian date {jd:?} is not finite or more than 1e7 days from J2000.0")
            }
        }
    }
}

impl std::error::Error for EpochError {}

/// The UTC start epoch of a run, with its distance from J2000.0 prepared for the rotation angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartEpoch {
    utc: Epoch,
    /// Whole UTC days from J2000.0 to the start.
    days: i64,
    /// Seconds of the start after those whole days, in [0, 86400).
    seconds: f64,
}

impl StartEpoch {
    /// Parses an ISO 8601 date and time or `JD <number> [UTC]` (module docs).
    pub fn parse(text: &str) -> Result<Self, EpochError> {
        let s = text.trim();
        let err = |reason: String| EpochError::Parse { input: text.to_string(), reason };
        if let Some(rest) = s.strip_prefix("JD") {
            let rest = rest.trim();
            let num = rest.strip_suffix("UTC").unwrap_or(rest).trim();
            let jd: f64 = num.parse().map_err(|e| err(format!("Julian date {num:?}: {e}")))?;
            return Self::from_julian_date_utc(jd);
        }
        if !s.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(err("it does not start with a year".into()));
        }
        let e = Epoch::from_gregorian_str(s).map_err(|e| err(e.to_string()))?;
        Ok(Self::from_epoch(e))
    }

    /// The start at a Julian date in UTC.
    pub fn from_julian_date_utc(jd: f64) -> Result<Self, EpochError> {
        let d = jd - JD_J2000;
        if d.is_nan() || d.abs() > MAX_DAYS_FROM_J2000 {
            return Err(EpochError::JulianDateOutOfRange { jd });
        }
        Ok(Self::from_epoch(j2000_utc() + d * Unit::Day))
    }

    /// The start at a hifitime epoch (any time scale; kept in UTC).
    pub fn from_epoch(epoch: Epoch) -> Self {
        let utc = epoch.to_time_scale(TimeScale::UTC);
        let ns = (utc.to_utc_duration() - j2000_utc().to_utc_duration()).total_nanoseconds();
        let days = ns.div_euclid(NS_PER_DAY);
        let rem = ns.rem_euclid(NS_PER_DAY);
        Self { utc, days: days as i64, seconds: rem as f64 * 1e-9 }
    }

    /// The start epoch (UTC).
    pub fn epoch(&self) -> Epoch {
        self.utc
    }

    /// The epoch t seconds after the start (UTC).
    pub fn at(&self, t: f64) -> Epoch {
        self.utc + t * Unit::Second
    }

    /// Julian date (UTC, taken as UT1) t seconds after the start. For display and interfaces:
    /// [`Self::earth_rotation_angle`] does not go through this f64.
    pub fn julian_date_utc(&self, t: f64) -> f64 {
        JD_J2000 + self.days as f64 + (self.seconds + t) / SECONDS_PER_DAY
    }

    /// The whole days and seconds from J2000.0 that [`StartEpoch::earth_rotation_angle`] reads
    /// (all it depends on besides t).
    pub fn rotation_origin(&self) -> (i64, f64) {
        (self.days, self.seconds)
    }

    /// Earth rotation angle θ [rad] in [0, 2π) t seconds after the start (IAU 2000, UT1 ≈ UTC).
    pub fn earth_rotation_angle(&self, t: f64) -> f64 {
        let s = self.seconds + t;
        let whole = (s / SECONDS_PER_DAY).floor();
        era_from_days(self.days as f64 + whole, s / SECONDS_PER_DAY - whole)
    }

    /// Decimal year (UTC calendar) t seconds after the start, e.g. 2025.5 at about 2 July 2025.
    pub fn decimal_year(&self, t: f64) -> f64 {
        decimal_year(&self.at(t))
    }
}

/// J2000.0 as a UTC epoch (2000-01-01T12:00:00 UTC).
fn j2000_utc() -> Epoch {
    Epoch::from_gregorian_utc_at_noon(2000, 1, 1)
}

/// ERA [rad] in [0, 2π) for D_U = whole + frac days of UT1 from J2000.0 (frac in [0, 1)).
fn era_from_days(whole: f64, frac: f64) -> f64 {
    // The one turn per day of the whole days is dropped exactly; only the excess rate multiplies
    // the full day count.
    let turns = ERA_J2000 + frac + ERA_EXCESS_RATE * (whole + frac);
    TAU * turns.rem_euclid(1.0)
}

/// Earth rotation angle [rad] in [0, 2π) at the two-part Julian date jd1 + jd2 in UT1, as SOFA's
/// `iauEra00` (the split is the caller's: e.g. 2400000.5 + MJD, or whole + fraction).
pub fn earth_rotation_angle(jd1: f64, jd2: f64) -> f64 {
    // Fractional days of each part, and the days from J2000.0, as iauEra00.
    let (d1, d2) = if jd1 < jd2 { (jd1, jd2) } else { (jd2, jd1) };
    let t = d1 + (d2 - JD_J2000);
    let f = d1.rem_euclid(1.0) + d2.rem_euclid(1.0);
    TAU * (f + ERA_J2000 + ERA_EXCESS_RATE * t).rem_euclid(1.0)
}

/// Decimal year of an epoch: UTC calendar year plus the elapsed fraction of it.
pub fn decimal_year(epoch: &Epoch) -> f64 {
    let utc = epoch.to_time_scale(TimeScale::UTC);
    let year = utc.year();
    let start = Epoch::from_gregorian_utc_at_midnight(year, 1, 1).to_utc_duration();
    let end = Epoch::from_gregorian_utc_at_midnight(year + 1, 1, 1).to_utc_duration();
    let frac = (utc.to_utc_duration() - start).to_seconds() / (end - start).to_seconds();
    f64::from(year) + frac
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SOFA's own test of iauEra00 (t_sofa_c.c, t_era00): iauEra00(2400000.5, 54388.0) =
    /// 0.4022837240028158102 rad, to 1e-12. pyerfa 2.0.1.5 (`erfa.era00(2400000.5, 54388.0)`)
    /// gives 0.40228372400281387.
    const SOFA_ERA_MJD54388: f64 = 0.402_283_724_002_815_8; // …8102, to f64

    #[test]
    fn era_matches_sofa_test_value() {
        assert!((earth_rotation_angle(2_400_000.5, 54_388.0) - SOFA_ERA_MJD54388).abs() < 1e-12);
        assert!((earth_rotation_angle(54_388.0, 2_400_000.5) - SOFA_ERA_MJD54388).abs() < 1e-12);
        // MJD 54388.0 is 2007-10-15T00:00:00 (UT1 ≈ UTC here), by text and by Julian date.
        for s in ["2007-10-15T00:00:00Z", "JD 2454388.5", "JD 2454388.5 UTC"] {
            let e = StartEpoch::parse(s).unwrap();
            assert!((e.earth_rotation_angle(0.0) - SOFA_ERA_MJD54388).abs() < 1e-12, "{s}");
        }
        // Reached from a day before, and from half a day before (t across a day boundary); one
        // day is 0.00273781191135448 of a turn more than a full turn.
        let e = StartEpoch::parse("2007-10-14T00:00:00Z").unwrap();
        assert!((e.earth_rotation_angle(86_400.0) - SOFA_ERA_MJD54388).abs() < 1e-12);
        let d = e.earth_rotation_angle(86_400.0) - e.earth_rotation_angle(0.0);
        assert!((d.rem_euclid(TAU) - TAU * ERA_EXCESS_RATE).abs() < 1e-12);
        let e = StartEpoch::parse("2007-10-14T12:00:00Z").unwrap();
        assert!((e.earth_rotation_angle(43_200.0) - SOFA_ERA_MJD54388).abs() < 1e-12);
        // At J2000.0 the constant term.
        let j2000 = StartEpoch::parse("2000-01-01T12:00:00").unwrap();
        assert!((j2000.earth_rotation_angle(0.0) - TAU * ERA_J2000).abs() < 1e-15);
        assert_eq!(j2000.julian_date_utc(0.0), JD_J2000);
    }

    #[test]
    fn era_rate_and_range() {
        let e = StartEpoch::parse("2025-06-01T03:04:05.5Z").unwrap();
        let mut prev = e.earth_rotation_angle(0.0);
        for k in 1..2000 {
            let t = 47.3 * k as f64;
            let a = e.earth_rotation_angle(t);
            assert!((0.0..TAU).contains(&a));
            let step = (a - prev).rem_euclid(TAU);
            assert!((step - ERA_RATE * 47.3).abs() < 1e-9, "{step}");
            prev = a;
        }
        // Negative times (before the start) continue the same line.
        let a = e.earth_rotation_angle(-1000.0);
        assert!(((e.earth_rotation_angle(0.0) - a).rem_euclid(TAU) - 1000.0 * ERA_RATE).abs() < 1e-10);
    }

    #[test]
    fn parses_iso_forms_and_julian_dates() {
        let base = StartEpoch::parse("2025-03-20T12:00:00Z").unwrap();
        for s in [
            "2025-03-20T12:00:00",
            "2025-03-20 12:00:00 UTC",
            "2025-03-20T14:00:00+02:00",
            "2025-03-20T07:30:00-04:30",
            "  2025-03-20T12:00:00Z ",
            "2025-03-20T12:00",
            "JD 2460755.0",
            "2025-03-20T12:00:37 TAI",
        ] {
            let e = StartEpoch::parse(s).unwrap();
            assert!((e.earth_rotation_angle(0.0) - base.earth_rotation_angle(0.0)).abs() < 1e-9, "{s}");
            assert_eq!(e.epoch().to_gregorian_utc().0, 2025);
        }
        let e = StartEpoch::parse("2025-03-20").unwrap();
        assert_eq!(e.epoch().to_gregorian_utc(), (2025, 3, 20, 0, 0, 0, 0));
        let e = StartEpoch::parse("2025-03-20T12:00:00.25Z").unwrap();
        assert_eq!(e.epoch().to_gregorian_utc(), (2025, 3, 20, 12, 0, 0, 250_000_000));
        assert!((e.julian_date_utc(0.0) - (2_460_755.0 + 0.25 / 86_400.0)).abs() < 1e-9);
        let e = StartEpoch::from_julian_date_utc(2_460_755.25).unwrap();
        assert_eq!(e.epoch().to_gregorian_utc(), (2025, 3, 20, 18, 0, 0, 0));
        assert_eq!(e.at(3600.0).to_gregorian_utc(), (2025, 3, 20, 19, 0, 0, 0));
    }

    #[test]
    fn refuses_bad_text_and_dates() {
        for s in [
            "",
            "garbage",
            "2025-02-30T00:00:00Z",
            "2025-13-01",
            "2025-03-20T25:00:00Z",
            "JD",
            "JD x",
            "JD 1 TAI",
        ] {
            let e = StartEpoch::parse(s).unwrap_err();
            assert!(matches!(e, EpochError::Parse { .. }), "{s}: {e:?}");
            let msg = e.to_string();
            assert!(msg.contains("ISO 8601") && msg.contains(&format!("{s:?}")), "{msg}");
        }
        for jd in [f64::NAN, f64::INFINITY, 1e300, -1e9] {
            assert!(matches!(
                StartEpoch::from_julian_date_utc(jd),
                Err(EpochError::JulianDateOutOfRange { .. })
            ));
        }
        assert!(matches!(StartEpoch::parse("JD inf"), Err(EpochError::JulianDateOutOfRange { .. })));
    }

    #[test]
    fn decimal_years() {
        let e = StartEpoch::parse("2025-01-01T00:00:00Z").unwrap();
        assert_eq!(e.decimal_year(0.0), 2025.0);
        // 2025 has 365 days, 2024 had 366.
        assert!((e.decimal_year(182.5 * 86_400.0) - 2025.5).abs() < 1e-12);
        assert!((e.decimal_year(-183.0 * 86_400.0) - 2024.5).abs() < 1e-12);
        assert!((e.decimal_year(365.0 * 86_400.0) - 2026.0).abs() < 1e-12);
        let e = StartEpoch::parse("2000-03-01").unwrap(); // 31 + 29 days into a leap year
        assert!((e.decimal_year(0.0) - (2000.0 + 60.0 / 366.0)).abs() < 1e-12);
        let e = StartEpoch::parse("1975-07-02T12:00:00Z").unwrap(); // 182.5 of 365 days
        assert!((e.decimal_year(0.0) - 1975.5).abs() < 1e-12);
    }
}
