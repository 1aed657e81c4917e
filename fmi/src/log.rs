//! The host's logger, for both versions: FMI 2's is called as
//! `logger(env, instanceName, status, category, "%s", text)` (the message always passes
//! through "%s", so a '%' in the text is never interpreted); FMI 3's as
//! `logMessage(env, status, category, text)` (no format). And the log categories the FMUs
//! declare ([`LOG_CATEGORIES`]).

use std::ffi::{c_void, CString};

use crate::fmi3::types::fmi3LogMessageCallback;
use crate::status::Status;
use crate::types::fmi2CallbackLogger;

pub use hyperlpv::fmu::LOG_CATEGORIES;

/// The log category of a message, by its status (positions in [`LOG_CATEGORIES`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Warning,
    Discard,
    Error,
    Fatal,
    Calls,
}

impl Category {
    /// The category of a message logged with `status` (OK: a call trace).
    pub fn of(status: Status) -> Category {
        match status {
            Status::OK => Category::Calls,
            Status::Warning => Category::Warning,
            Status::Discard => Category::Discard,
            Status::Error => Category::Error,
            Status::Fatal => Category::Fatal,
        }
    }
    /// Position in [`LOG_CATEGORIES`].
    pub fn index(self) -> usize {
        self as usize
    }
    /// Name as declared in modelDescription.xml.
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self.index()].0
    }
}

/// The host's callback, by version (either may be absent).
#[derive(Clone, Copy)]
enum Callback {
    Fmi2(fmi2CallbackLogger),
    Fmi3(fmi3LogMessageCallback),
}

/// A copy of the host's logger and environment (either may be NULL).
pub struct Logger {
    callback: Callback,
    env: *mut c_void,
    name: CString,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NUL bytes were replaced")
}

impl Logger {
    /// An FMI 2 logger for an instance called `name`.
    pub fn new(logger: fmi2CallbackLogger, env: *mut c_void, name: &str) -> Self {
        Logger {
            callback: Callback::Fmi2(logger),
            env,
            name: c_string(name),
        }
    }

    /// An FMI 3 logger (`logMessage`) for an instance called `name`.
    pub fn fmi3(log_message: fmi3LogMessageCallback, env: *mut c_void, name: &str) -> Self {
        Logger {
            callback: Callback::Fmi3(log_message),
            env,
            name: c_string(name),
        }
    }

    /// A logger that drops everything (no callback).
    pub fn none(name: &str) -> Self {
        Self::new(None, std::ptr::null_mut(), name)
    }

    /// Send one message.
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let cat = c_string(category);
        let msg = c_string(message);
        match self.callback {
            // SAFETY: the host guaranteed at fmi2Instantiate that `logger` is a valid
            // function with the FMI 2.0 signature; every string passed is NUL-terminated and
            // lives for the duration of the call; the format is a literal "%s".
            Callback::Fmi2(Some(f)) => unsafe {
                f(
                    self.env,
                    self.name.as_ptr(),
                    status.into(),
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            },
            // SAFETY: the host guaranteed at fmi3Instantiate* that `logMessage` is a valid
            // function with the FMI 3.0 signature; the strings live for the call.
            Callback::Fmi3(Some(f)) => unsafe {
                f(self.env, status.into(), cat.as_ptr(), msg.as_ptr())
            },
            Callback::Fmi2(None) | Callback::Fmi3(None) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categories_match_the_declared_list() {
        assert_eq!(Category::Warning.name(), "logStatusWarning");
        assert_eq!(Category::Discard.name(), "logStatusDiscard");
        assert_eq!(Category::Error.name(), "logStatusError");
        assert_eq!(Category::Fatal.name(), "logStatusFatal");
        assert_eq!(Category::Calls.name(), "logCalls");
    }
}
