//! Without the `live` feature there is no live view: [`LiveChannels`] has no
//! values, so the writer's `live` is always `None` and its sends compile away.

/// The live view's channels, which cannot exist without the `live` feature.
pub(crate) enum LiveChannels {}

impl LiveChannels {
    pub(crate) fn statics_sent(&self) {
        match *self {}
    }

    pub(crate) fn resend_statics(&self, _log_time: u64, _statics: &[(u16, Vec<u8>)]) {
        match *self {}
    }

    pub(crate) fn broadcast_time(&self, _log_time: u64) {
        match *self {}
    }

    pub(crate) fn take_notices(&self) -> Vec<String> {
        match *self {}
    }

    pub(crate) fn publish(&self, _id: u16, _log_time: u64, _payload: &[u8]) {
        match *self {}
    }
}
