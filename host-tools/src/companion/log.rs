//! The companion's event log: one JSON object a line, each with its event
//! name (`event`) and the seconds since start (`t`), written to a file for
//! the operator and the tests and handed to an observer (the binary prints
//! a line of each).

use std::io::Write;
use std::time::Instant;

use serde_json::{Value, json};

/// Events the companion logs.
pub mod event {
    /// The autopilot was heard.
    pub const CONNECTED: &str = "connected";
    /// A mission went up and was acknowledged.
    pub const UPLOADED: &str = "uploaded";
    /// The mission read back agreed item by item.
    pub const VERIFIED: &str = "verified";
    /// The current item was set.
    pub const CURRENT: &str = "current";
    /// A fence zone appeared.
    pub const ZONE_ADDED: &str = "zone_added";
    /// A fence zone went away.
    pub const ZONE_REMOVED: &str = "zone_removed";
    /// A plan in flight ended.
    pub const REPLAN: &str = "replan";
    /// The vehicle was stopped in its mission.
    pub const PAUSED: &str = "paused";
    /// The vehicle flies its mission again.
    pub const RESUMED: &str = "resumed";
    /// Something failed (said in `what`); the companion goes on.
    pub const ERROR: &str = "error";
    /// The companion stopped (`--duration` ran out, or the link is gone).
    pub const STOPPED: &str = "stopped";
}

/// Where events go.
pub struct Log {
    t0: Instant,
    file: Option<std::fs::File>,
    observer: Box<dyn FnMut(&Value)>,
}

impl Log {
    /// A log to `file` (if any) and `observer`.
    pub fn new(file: Option<std::fs::File>, observer: Box<dyn FnMut(&Value)>) -> Self {
        Log {
            t0: Instant::now(),
            file,
            observer,
        }
    }

    /// Seconds since the log began.
    pub fn now(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Logs `name` with `fields` (an object; other values go under `value`).
    pub fn event(&mut self, name: &str, fields: Value) {
        let mut v = json!({"event": name, "t": (self.now() * 1000.0).round() / 1000.0});
        match fields {
            Value::Object(m) => {
                for (k, x) in m {
                    v[k] = x;
                }
            }
            Value::Null => {}
            other => v["value"] = other,
        }
        if let Some(f) = &mut self.file {
            // A full disk must not stop the aircraft's companion: the line
            // is lost, the observer still gets it.
            let _ = writeln!(f, "{v}").and_then(|()| f.flush());
        }
        (self.observer)(&v);
    }

    /// Logs an error.
    pub fn error(&mut self, what: impl std::fmt::Display) {
        self.event(event::ERROR, json!({"what": what.to_string()}));
    }
}
