//! Logging through the master's callback, by the categories of the model description. Every
//! line starts with `[instanceName] `, so that a master with several instances can tell
//! which one spoke.

use super::Status;

/// The log categories of the runtime, by [`Category`]: every model's description declares
/// exactly these (modelDescription/variables.toml does for the coupler; a test checks).
pub const LOG_CATEGORIES: [&str; 5] =
    ["logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logCalls"];

/// Index of a category in LOG_CATEGORIES.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Warning = 0,
    Discard = 1,
    Error = 2,
    Fatal = 3,
    Calls = 4,
}

impl Category {
    pub fn for_status(status: Status) -> Category {
        match status {
            Status::Warning => Category::Warning,
            Status::Discard => Category::Discard,
            Status::Fatal => Category::Fatal,
            Status::Ok | Status::Error => Category::Error,
        }
    }

    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize]
    }
}

/// The skin's side of logging: hands one line to the master's C callback.
pub trait LogSink {
    fn log(&self, status: Status, category: &str, message: &str);
}

/// The master's logger and which categories are on.
pub struct Logger {
    sink: Box<dyn LogSink>,
    instance_name: String,
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    /// Status categories start on (a status without its reason helps nobody); call logging
    /// follows `logging_on`.
    pub fn new(sink: Box<dyn LogSink>, instance_name: &str, logging_on: bool) -> Logger {
        let mut enabled = [true; LOG_CATEGORIES.len()];
        enabled[Category::Calls as usize] = logging_on;
        Logger { sink, instance_name: instance_name.to_string(), enabled }
    }

    /// The skin's set-debug-logging call: no categories means all of them. Returns the
    /// unknown name.
    pub fn set_categories<'a>(&mut self, on: bool, names: &[&'a str]) -> Result<(), &'a str> {
        if names.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for name in names {
            let idx = LOG_CATEGORIES.iter().position(|c| c == name).ok_or(*name)?;
            self.enabled[idx] = on;
        }
        Ok(())
    }

    /// Discards, errors and fatal errors are always logged, whatever the categories: a
    /// master never gets them without being told why. A Discard's reason goes to the logger
    /// with status Warning (its category still says Discard): libcosim logs an FMU's Discard
    /// messages at debug level, hidden at the warning level users set, while libcosim, fmpy
    /// and OMSimulator all show Warning.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        let always = matches!(category, Category::Discard | Category::Error | Category::Fatal);
        if always || self.enabled[category as usize] {
            let shown = if status == Status::Discard { Status::Warning } else { status };
            self.sink.log(shown, category.name(), &format!("[{}] {message}", self.instance_name));
        }
    }

    /// Whether a call log line would be emitted (so the hot path builds no string otherwise).
    #[inline]
    pub fn logs_calls(&self) -> bool {
        self.enabled[Category::Calls as usize]
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_coupler_declares_the_runtime_categories() {
        assert_eq!(crate::variables::LOG_CATEGORIES, super::LOG_CATEGORIES);
    }
}
