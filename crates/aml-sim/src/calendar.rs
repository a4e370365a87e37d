//! Seconds since the Unix epoch as a civil date and time (UTC), for the trace's protobuf
//! timestamps (RFC 3339) and the dated headers of files the REPL writes.

/// A UTC date and time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Civil {
    /// The year.
    pub year: i64,
    /// 1 to 12.
    pub month: u32,
    /// 1 to 31.
    pub day: u32,
    /// 0 to 23.
    pub hour: u32,
    /// 0 to 59.
    pub minute: u32,
    /// 0 to 59.
    pub second: u32,
}

/// `secs` seconds after 1970-01-01 00:00:00 UTC (Howard Hinnant's `civil_from_days`).
pub fn civil(secs: u64) -> Civil {
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (hour, minute, second) = ((rest / 3600) as u32, (rest % 3600 / 60) as u32, (rest % 60) as u32);
    Civil { year, month, day, hour, minute, second }
}

#[cfg(test)]
mod tests {
    use super::{Civil, civil};

    #[test]
    fn dates_are_the_calendar_s() {
        let at = |secs| {
            let Civil { year, month, day, hour, minute, second } = civil(secs);
            (year, month, day, hour, minute, second)
        };
        assert_eq!(at(0), (1970, 1, 1, 0, 0, 0));
        assert_eq!(at(951_782_400), (2000, 2, 29, 0, 0, 0));
        assert_eq!(at(1_548_054_420), (2019, 1, 21, 7, 7, 0));
        assert_eq!(at(4_107_542_399), (2100, 2, 28, 23, 59, 59));
    }
}
