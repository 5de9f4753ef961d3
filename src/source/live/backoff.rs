//! How long a reconnecting link waits before its next attempt. A link that fails to open, or
//! opens and closes before it delivered anything (an endpoint that accepts and hangs up), waits
//! twice as long each time up to a cap, so a dead or hostile peer costs a few attempts a
//! minute instead of thousands a second; a link that delivered data starts again from the
//! shortest wait.

use std::time::Duration;

/// Reconnection attempts and the wait before the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backoff {
    /// Attempts since the link last delivered data.
    pub attempt: u32,
    first_s: f64,
    cap_s: f64,
}

impl Backoff {
    /// A back-off starting at `first_s` and doubling to at most `cap_s`.
    pub const fn new(first_s: f64, cap_s: f64) -> Self {
        Self {
            attempt: 0,
            first_s,
            cap_s,
        }
    }

    /// One more attempt failed (or a connection ended having delivered nothing): the wait
    /// before the next one.
    pub fn failed(&mut self) -> Duration {
        self.attempt = self.attempt.saturating_add(1);
        let doublings = self.attempt.min(30) as i32 - 1;
        Duration::from_secs_f64((self.first_s * 2f64.powi(doublings)).min(self.cap_s))
    }

    /// The link delivered data: the next failure waits the shortest time again.
    pub fn delivered(&mut self) {
        self.attempt = 0;
    }
}

/// Test support: accepts every connection to `listener` and closes it at once, for `for_`;
/// the number accepted (an endpoint that accepts and hangs up).
#[cfg(test)]
pub(crate) fn hang_up_on_every_connection(listener: &std::net::TcpListener, for_: Duration) -> u32 {
    listener.set_nonblocking(true).expect("nonblocking");
    let (mut accepted, t) = (0u32, std::time::Instant::now());
    while t.elapsed() < for_ {
        match listener.accept() {
            Ok((c, _)) => {
                accepted += 1;
                drop(c);
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    accepted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_double_to_the_cap_and_start_again_after_data() {
        let mut b = Backoff::new(0.25, 4.0);
        let waits: Vec<f64> = (0..8).map(|_| b.failed().as_secs_f64()).collect();
        assert_eq!(waits, [0.25, 0.5, 1.0, 2.0, 4.0, 4.0, 4.0, 4.0]);
        assert_eq!(b.attempt, 8);
        b.delivered();
        let wait = b.failed().as_secs_f64();
        assert_eq!((b.attempt, wait), (1, 0.25));
        let mut many = Backoff::new(0.25, 4.0);
        for _ in 0..100_000 {
            many.failed();
        }
        assert_eq!(
            many.failed().as_secs_f64(),
            4.0,
            "no overflow after many attempts"
        );
    }
}
