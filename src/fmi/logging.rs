//! Statuses, log categories and the host's logger.
//!
//! The host's `fmi2CallbackLogger` is a C variadic whose `message` is a printf format. Every
//! message goes out as the argument of a constant `"%s"` format, so a `%` in a message (a
//! variable name, a path) can never make the host read its stack.

use fmi_sys::fmi2 as c;
use std::ffi::{CStr, CString};

/// FMI 2.0 status, ordered by severity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    pub fn to_c(self) -> c::fmi2Status {
        match self {
            Status::Ok => c::fmi2Status_fmi2OK,
            Status::Warning => c::fmi2Status_fmi2Warning,
            Status::Discard => c::fmi2Status_fmi2Discard,
            Status::Error => c::fmi2Status_fmi2Error,
            Status::Fatal => c::fmi2Status_fmi2Fatal,
            Status::Pending => c::fmi2Status_fmi2Pending,
        }
    }
}

/// The `<LogCategories>` of every FMU built by this crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events,
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    All,
}

impl Category {
    pub const ALL: [Category; 6] = [
        Category::Events,
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
        Category::All,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Category::Events => "logEvents",
            Category::StatusWarning => "logStatusWarning",
            Category::StatusDiscard => "logStatusDiscard",
            Category::StatusError => "logStatusError",
            Category::StatusFatal => "logStatusFatal",
            Category::All => "logAll",
        }
    }

    fn c_name(self) -> &'static CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
            Category::All => c"logAll",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Category::Events => {
                "Model events: a discrete condition of the model set or cleared over a step"
            }
            Category::StatusWarning => "Messages with status Warning (on unless switched off)",
            Category::StatusDiscard => {
                "Messages with status Discard: a step that failed (on unless switched off)"
            }
            Category::StatusError => "Messages with status Error (always sent)",
            Category::StatusFatal => "Messages with status Fatal (always sent)",
            Category::All => "Every category, and a debug trace of every FMI call",
        }
    }

    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The category of a message with this status.
    pub fn of_status(status: Status) -> Category {
        match status {
            Status::Ok | Status::Pending => Category::All,
            Status::Warning => Category::StatusWarning,
            Status::Discard => Category::StatusDiscard,
            Status::Error => Category::StatusError,
            Status::Fatal => Category::StatusFatal,
        }
    }
}

/// One message as a Rust sink receives it.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub status: Status,
    pub category: &'static str,
    pub message: String,
}

/// Where messages go: the host's C callback, or (for Rust hosts and tests) a shared vector.
enum Sink {
    Host {
        callback: c::fmi2CallbackLogger,
        environment: c::fmi2ComponentEnvironment,
    },
    Records(std::sync::Arc<std::sync::Mutex<Vec<Record>>>),
    /// FMI 3.0's fmi3LogMessageCallback: not variadic, the message is plain text.
    Fmi3 {
        callback: fmi_sys::fmi3::fmi3LogMessageCallback,
        environment: fmi_sys::fmi3::fmi3InstanceEnvironment,
    },
}

/// The host's logger with the instance name and component environment it was given, and which
/// categories are switched on.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: [bool; 6],
}

/// Turns text into a C string, keeping an interior NUL visible instead of cutting the text.
fn c_text(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).unwrap_or_default()
}

impl Logger {
    pub fn new(
        callback: c::fmi2CallbackLogger,
        environment: c::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Host {
                callback,
                environment,
            },
            instance_name: c_text(instance_name),
            enabled: Self::initial(logging_on),
        }
    }

    /// An FMI 3.0 host's logger (fmi3Instantiate*'s `logMessage` and `instanceEnvironment`).
    pub fn fmi3(
        callback: fmi_sys::fmi3::fmi3LogMessageCallback,
        environment: fmi_sys::fmi3::fmi3InstanceEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Fmi3 {
                callback,
                environment,
            },
            instance_name: c_text(instance_name),
            enabled: Self::initial(logging_on),
        }
    }

    /// A logger that appends every message it sends to `records`.
    pub fn to_records(
        records: std::sync::Arc<std::sync::Mutex<Vec<Record>>>,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Records(records),
            instance_name: c_text(instance_name),
            enabled: Self::initial(logging_on),
        }
    }

    /// A logger that drops everything (tests, and hosts that gave none).
    pub fn silent() -> Self {
        Logger::new(None, std::ptr::null_mut(), "", false)
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// Status messages (warnings, discards, errors) are on whatever `loggingOn` says: they are
    /// not debug logging. `loggingOn` switches the debug categories (logEvents, logAll).
    fn initial(logging_on: bool) -> [bool; 6] {
        let mut e = [true; 6];
        e[Category::Events as usize] = logging_on;
        e[Category::All as usize] = logging_on;
        e
    }

    /// `fmi2SetDebugLogging` with no categories: the debug categories follow `on`; status
    /// categories are switched on by `on` and only off when named explicitly.
    pub fn set_all(&mut self, on: bool) {
        if on {
            self.enabled = [true; 6];
        } else {
            self.enabled[Category::Events as usize] = false;
            self.enabled[Category::All as usize] = false;
        }
    }

    /// Back to the state fmi2Instantiate gave (fmi2Reset).
    pub fn restore(&mut self, logging_on: bool) {
        self.enabled = Self::initial(logging_on);
    }

    pub fn set(&mut self, category: Category, on: bool) {
        self.enabled[category as usize] = on;
    }

    /// Whether `category` is on (logAll switches every category on).
    pub fn is_enabled(&self, category: Category) -> bool {
        self.enabled[category as usize] || self.enabled[Category::All as usize]
    }

    /// Whether a message would reach the host (errors always do).
    pub fn wants(&self, status: Status, category: Category) -> bool {
        let connected = match &self.sink {
            Sink::Host { callback, .. } => callback.is_some(),
            Sink::Fmi3 { callback, .. } => callback.is_some(),
            Sink::Records(_) => true,
        };
        connected && (matches!(status, Status::Error | Status::Fatal) || self.is_enabled(category))
    }

    /// Sends one line to the host's logger, if it wants it.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.wants(status, category) {
            return;
        }
        let (callback, environment) = match &self.sink {
            Sink::Host {
                callback: Some(callback),
                environment,
            } => (*callback, *environment),
            Sink::Host { callback: None, .. } => return,
            Sink::Fmi3 {
                callback,
                environment,
            } => {
                let Some(callback) = callback else { return };
                let message = c_text(message);
                // SAFETY: the host's fmi3LogMessageCallback, copied at instantiation and
                // callable for the instance's lifetime (FMI 3.0.2, section 2.3.1); both strings
                // are NUL-terminated and live until it returns.
                unsafe {
                    callback(
                        *environment,
                        crate::fmi::fmi3::status(status),
                        category.c_name().as_ptr(),
                        message.as_ptr(),
                    );
                }
                return;
            }
            Sink::Records(records) => {
                if let Ok(mut r) = records.lock() {
                    r.push(Record {
                        status,
                        category: category.name(),
                        message: message.to_string(),
                    });
                }
                return;
            }
        };
        let message = c_text(message);
        // SAFETY: `callback` is the host's fmi2CallbackLogger, copied at instantiation; the
        // standard requires it to stay callable for the instance's lifetime. Every pointer
        // passed is a NUL-terminated string that lives until the call returns, and the format
        // "%s" consumes exactly the one `char *` vararg given.
        unsafe {
            callback(
                environment,
                self.instance_name.as_ptr(),
                status.to_c(),
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

/// Logs through a host's callback before an instance exists (fmi2Instantiate's failures).
pub fn log_without_instance(
    callback: c::fmi2CallbackLogger,
    environment: c::fmi2ComponentEnvironment,
    instance_name: &str,
    message: &str,
) {
    let logger = Logger::new(callback, environment, instance_name, false);
    logger.log(Status::Error, Category::StatusError, message);
}
