//! Logging through the master's callback, by the categories of the model description.

use super::types::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Fmi2Status};
use super::variables::LOG_CATEGORIES;
use std::ffi::CString;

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
    pub fn for_status(status: Fmi2Status) -> Category {
        match status {
            Fmi2Status::Warning => Category::Warning,
            Fmi2Status::Discard => Category::Discard,
            Fmi2Status::Fatal => Category::Fatal,
            _ => Category::Error,
        }
    }

    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize]
    }
}

/// The master's logger, its environment and which categories are on.
pub struct Logger {
    callback: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

/// '%' would be read as a printf conversion by C loggers.
pub fn printf_safe(message: &str) -> CString {
    let escaped = message.replace('%', "%%").replace('\0', "\\0");
    CString::new(escaped).expect("NULs were replaced")
}

impl Logger {
    pub fn new(
        callback: Fmi2CallbackLogger,
        environment: Fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Logger {
        Logger { callback, environment, instance_name, enabled: [logging_on; LOG_CATEGORIES.len()] }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// fmi2SetDebugLogging: no categories means all of them. Returns the unknown name.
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

    pub fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }

    /// Calls are logged only when their category is on; errors and fatal errors always, so
    /// that a master never gets fmi2Error without being told why.
    pub fn log(&self, status: Fmi2Status, category: Category, message: &str) {
        let always = matches!(category, Category::Error | Category::Fatal);
        if !(always || self.enabled(category)) {
            return;
        }
        if let Some(callback) = self.callback {
            let category_c = CString::new(category.name()).expect("no NUL in category");
            let message_c = printf_safe(message);
            // SAFETY: the master gave this callback for this environment at instantiation;
            // every pointer passed lives until the call returns.
            unsafe {
                callback(
                    self.environment,
                    self.instance_name.as_ptr(),
                    status,
                    category_c.as_ptr(),
                    message_c.as_ptr(),
                );
            }
        }
    }

    /// Whether a call log line would be emitted (so the hot path builds no string otherwise).
    #[inline]
    pub fn logs_calls(&self) -> bool {
        self.enabled[Category::Calls as usize] && self.callback.is_some()
    }
}
