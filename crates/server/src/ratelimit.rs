//! A token bucket per client: `burst` messages at once, `per_second` sustained; a
//! message that finds the bucket empty is dropped.

use std::time::Instant;

/// How many messages a client may send.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimit {
    /// Sustained rate, messages per second. Default 60 (the page sends 20 drives/s).
    pub per_second: f64,
    /// Messages at once after a quiet spell. Default 120.
    pub burst: f64,
}

impl Default for RateLimit {
    fn default() -> RateLimit {
        RateLimit {
            per_second: 60.0,
            burst: 120.0,
        }
    }
}

/// One client's bucket.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TokenBucket {
    limit: RateLimit,
    tokens: f64,
    last: Instant,
}

impl TokenBucket {
    /// A full bucket.
    pub(crate) fn new(limit: RateLimit, now: Instant) -> TokenBucket {
        TokenBucket {
            limit,
            tokens: limit.burst,
            last: now,
        }
    }

    /// Takes one token at `now`; false (and nothing taken) when there is none.
    pub(crate) fn take(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = self.last.max(now);
        self.tokens = (self.tokens + dt * self.limit.per_second).min(self.limit.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_burst_then_the_sustained_rate() {
        let t0 = Instant::now();
        let mut b = TokenBucket::new(
            RateLimit {
                per_second: 60.0,
                burst: 120.0,
            },
            t0,
        );
        assert_eq!((0..200).filter(|_| b.take(t0)).count(), 120);
        // One second later: 60 more, not 120.
        let t1 = t0 + Duration::from_secs(1);
        assert_eq!((0..200).filter(|_| b.take(t1)).count(), 60);
        // A long pause refills to the burst only.
        let t2 = t1 + Duration::from_secs(100);
        assert_eq!((0..500).filter(|_| b.take(t2)).count(), 120);
        // Time going backwards takes nothing extra.
        assert!(!b.take(t0));
    }
}
