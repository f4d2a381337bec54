//! Helpers for tests of this layer and of models behind it (unit tests here, integration tests
//! in `tests/`): an instance whose log is captured, and checks on that log.
#![doc(hidden)]

use super::instance::Instance;
use super::logging::{Logger, Record, Status};
use super::model::{Context, FmuModel};
use std::sync::{Arc, Mutex};

/// The messages an instance sent.
pub type Log = Arc<Mutex<Vec<Record>>>;

/// A new instance of `M` (state instantiated) whose messages go to the returned log.
pub fn recorded<M: FmuModel>(logging_on: bool) -> (Instance<M>, Log) {
    let log: Log = Default::default();
    let logger = Logger::to_records(log.clone(), "test", logging_on);
    let instance = Instance::<M>::new(Context::default(), logger, logging_on);
    (instance, log)
}

/// The messages logged since the last call.
pub fn take(log: &Log) -> Vec<Record> {
    std::mem::take(&mut *log.lock().unwrap())
}

/// Asserts exactly one message since the last call, an error, containing every `parts`.
pub fn one_error(log: &Log, parts: &[&str]) {
    let records = take(log);
    assert_eq!(records.len(), 1, "{records:#?}");
    let r = &records[0];
    assert_eq!(r.status, Status::Error, "{r:?}");
    for p in parts {
        assert!(r.message.contains(p), "{:?} lacks {p:?}", r.message);
    }
}
