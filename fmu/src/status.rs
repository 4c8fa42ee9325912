//! fmi2Status as a type, and the log filter of one component.

use maglev::fmi::LogCategory;

/// The fmi2Status values (FMI 2.0, sec. 2.1.3).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The value passed through the C ABI.
    pub fn code(self) -> i32 {
        self as i32
    }

    pub fn from_code(c: u32) -> Option<Status> {
        Some(match c {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }

    /// The category a message with this status is logged under.
    pub fn category(self) -> LogCategory {
        match self {
            Status::Warning => LogCategory::StatusWarning,
            Status::Discard => LogCategory::StatusDiscard,
            Status::Fatal => LogCategory::StatusFatal,
            Status::Error => LogCategory::StatusError,
            Status::Ok | Status::Pending => LogCategory::Calls,
        }
    }
}

/// Which log categories fmi2SetDebugLogging has switched on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogFilter {
    on: [bool; LogCategory::ALL.len()],
}

impl LogFilter {
    /// Every category on or off.
    pub fn all(on: bool) -> Self {
        LogFilter { on: [on; LogCategory::ALL.len()] }
    }

    /// The categories on after fmi2Instantiate with loggingOn: all but
    /// `logCalls`, a line per call (libcosim instantiates with loggingOn, so
    /// it would print a line per step); fmi2SetDebugLogging turns it on.
    pub fn default_on() -> Self {
        let mut f = LogFilter::all(true);
        f.set(LogCategory::Calls, false);
        f
    }

    fn slot(c: LogCategory) -> usize {
        LogCategory::ALL.iter().position(|&x| x == c).unwrap_or(0)
    }

    pub fn is_on(&self, c: LogCategory) -> bool {
        self.on[Self::slot(c)]
    }

    pub fn set(&mut self, c: LogCategory, on: bool) {
        self.on[Self::slot(c)] = on;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_filter_is_by_name() {
        for s in [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal, Status::Pending] {
            assert_eq!(Status::from_code(s.code() as u32), Some(s));
        }
        assert_eq!(Status::from_code(6), None);
        let mut f = LogFilter::all(false);
        f.set(LogCategory::Calls, true);
        assert!(f.is_on(LogCategory::Calls) && !f.is_on(LogCategory::StatusError));
    }
}
