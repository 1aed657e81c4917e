//! The host's logger, called as `logger(env, instanceName, status, category, "%s", text)`:
//! the message is always passed through "%s", so a '%' in the text is never interpreted.
//! And the log categories the FMUs declare ([`LOG_CATEGORIES`]).

use std::ffi::CString;

use crate::types::fmi2Status::{self, *};
use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment};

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
    /// The category of a message logged with `status` (fmi2OK: a call trace).
    pub fn of(status: fmi2Status) -> Category {
        match status {
            fmi2OK | fmi2Pending => Category::Calls,
            fmi2Warning => Category::Warning,
            fmi2Discard => Category::Discard,
            fmi2Error => Category::Error,
            fmi2Fatal => Category::Fatal,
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

/// A copy of the host's logger and environment (either may be NULL).
pub struct Logger {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NUL bytes were replaced")
}

impl Logger {
    /// A logger for an instance called `name`.
    pub fn new(logger: fmi2CallbackLogger, env: fmi2ComponentEnvironment, name: &str) -> Self {
        Logger {
            logger,
            env,
            name: c_string(name),
        }
    }

    /// A logger that drops everything (no callback).
    pub fn none(name: &str) -> Self {
        Self::new(None, std::ptr::null_mut(), name)
    }

    /// Send one message.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if let Some(f) = self.logger {
            let cat = c_string(category);
            let msg = c_string(message);
            // SAFETY: the host guaranteed at fmi2Instantiate that `logger` is a valid
            // function with the FMI 2.0 signature; every string passed is NUL-terminated and
            // lives for the duration of the call; the format is a literal "%s".
            unsafe {
                f(
                    self.env,
                    self.name.as_ptr(),
                    status,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            }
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
