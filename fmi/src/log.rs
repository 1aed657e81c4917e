//! The host's logger, called as `logger(env, instanceName, status, category, "%s", text)`:
//! the message is always passed through "%s", so a '%' in the text is never interpreted.

use std::ffi::CString;

use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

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
