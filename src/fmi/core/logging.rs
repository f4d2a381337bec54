//! Statuses, log categories and the logger an instance sends its messages to.
//!
//! A standard gives the host's callback as a [`HostLog`] (FMI 2.0's is a C variadic whose
//! `message` is a printf format, FMI 3.0's is not); the logger decides what is sent: a category
//! on ([`Logger::wants`]) and a host that gave a callback. Error and Fatal messages are always
//! sent: every refused call is one log line naming the function.

use std::ffi::{CStr, CString};
use std::sync::{Arc, Mutex};

/// The status of a call, ordered by severity (no call is asynchronous, so none is pending).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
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

    pub fn c_name(self) -> &'static CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
            Category::All => c"logAll",
        }
    }

    /// What the category holds; when it is sent is the standard's rule (see
    /// [`super::calling_sequence::Standard::debug_categories`]).
    pub fn description(self) -> &'static str {
        match self {
            Category::Events => {
                "Model events: a discrete condition of the model set or cleared over a step"
            }
            Category::StatusWarning => "Messages with status Warning",
            Category::StatusDiscard => "Messages with status Discard: a step that failed",
            Category::StatusError => "Messages with status Error",
            Category::StatusFatal => "Messages with status Fatal",
            Category::All => "Every category, and a debug trace of every FMI call",
        }
    }

    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether messages of this category are sent whatever the settings say.
    pub fn always_sent(self) -> bool {
        matches!(self, Category::StatusError | Category::StatusFatal)
    }
}

/// The host's log callback, as a standard hands it to the core.
pub trait HostLog {
    /// Sends one message; every text is NUL-terminated and lives until the call returns.
    fn send(&self, instance_name: &CStr, status: Status, category: &CStr, message: &CStr);
}

/// One message as a Rust sink receives it.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub status: Status,
    pub category: &'static str,
    pub message: String,
}

/// Where messages go: the host's callback, or (for Rust hosts and tests) a shared vector.
enum Sink {
    Host(Box<dyn HostLog>),
    Records(Arc<Mutex<Vec<Record>>>),
    None,
}

/// The host's logger with the instance name it was given, and which categories are switched
/// on.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: [bool; 6],
    /// By category: a message of it reaches the host (a sink, and the category or logAll on),
    /// kept with `enabled` so that the test on every call's success path is one load.
    wanted: [bool; 6],
    /// `loggingOn` at instantiation, what a reset returns to.
    logging_on: bool,
    /// The categories `loggingOn` switches (the standard's rule; see [`Logger::follow`]).
    debug: &'static [Category],
}

/// Turns text into a C string, keeping an interior NUL visible instead of cutting the text.
fn c_text(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).unwrap_or_default()
}

/// Until an instance applies its standard's rule: `loggingOn` switches the debug categories.
const DEBUG: &[Category] = &[Category::Events, Category::All];

impl Logger {
    fn with(sink: Sink, instance_name: &str, logging_on: bool) -> Self {
        let mut logger = Logger {
            sink,
            instance_name: c_text(instance_name),
            enabled: [true; 6],
            wanted: [false; 6],
            logging_on,
            debug: DEBUG,
        };
        logger.restore();
        logger
    }

    /// A logger sending to the host's callback (`None`: the host gave none).
    pub fn host(
        callback: Option<impl HostLog + 'static>,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        let sink = callback.map_or(Sink::None, |h| Sink::Host(Box::new(h)));
        Logger::with(sink, instance_name, logging_on)
    }

    /// A logger that appends every message it sends to `records`.
    pub fn to_records(
        records: Arc<Mutex<Vec<Record>>>,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger::with(Sink::Records(records), instance_name, logging_on)
    }

    /// A logger that drops everything (tests, and hosts that gave none).
    pub fn silent() -> Self {
        Logger::with(Sink::None, "", false)
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// Follows a standard's rule: `debug` are the categories `loggingOn` switches; the others
    /// are on unless switched off by name.
    pub fn follow(&mut self, debug: &'static [Category]) {
        self.debug = debug;
        self.restore();
    }

    /// SetDebugLogging with no categories: every category on, or the debug ones off.
    pub fn set_all(&mut self, on: bool) {
        if on {
            self.enabled = [true; 6];
        } else {
            for c in self.debug {
                self.enabled[*c as usize] = false;
            }
        }
        self.update_wanted();
    }

    /// Back to the settings of instantiation (a reset).
    pub fn restore(&mut self) {
        self.enabled = [true; 6];
        for c in self.debug {
            self.enabled[*c as usize] = self.logging_on;
        }
        self.update_wanted();
    }

    pub fn set(&mut self, category: Category, on: bool) {
        self.enabled[category as usize] = on;
        self.update_wanted();
    }

    fn update_wanted(&mut self) {
        let sink = !matches!(self.sink, Sink::None);
        let all = self.enabled[Category::All as usize];
        self.wanted = self.enabled.map(|on| sink && (on || all));
    }

    /// Whether `category` is on (logAll switches every category on).
    #[inline]
    pub fn is_enabled(&self, category: Category) -> bool {
        self.enabled[category as usize] || self.enabled[Category::All as usize]
    }

    /// Whether a message would reach the host (errors always do). Inlined: with a constant
    /// status and category it is one load and one test, on every call's success path.
    #[inline]
    pub fn wants(&self, status: Status, category: Category) -> bool {
        if matches!(status, Status::Error | Status::Fatal) {
            !matches!(self.sink, Sink::None)
        } else {
            self.wanted[category as usize]
        }
    }

    /// Sends one line to the host's logger, if it wants it.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.wants(status, category) {
            return;
        }
        match &self.sink {
            Sink::Host(host) => {
                let message = c_text(message);
                host.send(&self.instance_name, status, category.c_name(), &message);
            }
            Sink::Records(records) => {
                if let Ok(mut r) = records.lock() {
                    r.push(Record {
                        status,
                        category: category.name(),
                        message: message.to_string(),
                    });
                }
            }
            Sink::None => {}
        }
    }
}
