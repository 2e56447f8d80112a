//! The inhibitor bridge of CRL (the paper's methods): the one place where the adaptive layer touches
//! the reactive layer. An [`Inhibitor`] turns the round's [`Action`] into an [`Inhibition`].
//!
//! [`PaperBridge`] is the paper's mapping; `()` is the no-op bridge that inhibits nothing, so a
//! model without the bridge is a value, not a branch.
//!
//! This crate knows the vocabulary of both layers and nothing of bodies, games or metrics.

use crl_adaptive::Action;
use crl_reactive::Inhibition;

/// Maps an adaptive action to the reactive behaviours it switches off for the round.
pub trait Inhibitor: Send + Sync {
    /// The inhibition for `action`.
    fn inhibition(&self, action: Action) -> Inhibition;
}

/// The paper's bridge: go-high inhibits low-spot seeking, go-low inhibits high-spot seeking,
/// none inhibits nothing; collision avoidance is never inhibited.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PaperBridge;

impl Inhibitor for PaperBridge {
    fn inhibition(&self, action: Action) -> Inhibition {
        match action {
            Action::GoHigh => Inhibition {
                seek_low: true,
                ..Inhibition::default()
            },
            Action::GoLow => Inhibition {
                seek_high: true,
                ..Inhibition::default()
            },
            Action::None => Inhibition::default(),
        }
    }
}

/// No bridge: nothing is ever inhibited.
impl Inhibitor for () {
    fn inhibition(&self, _: Action) -> Inhibition {
        Inhibition::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_bridge_for_each_action() {
        let b = PaperBridge;
        let cases = [
            (
                Action::GoHigh,
                Inhibition {
                    seek_high: false,
                    seek_low: true,
                    avoid: false,
                },
            ),
            (
                Action::GoLow,
                Inhibition {
                    seek_high: true,
                    seek_low: false,
                    avoid: false,
                },
            ),
            (
                Action::None,
                Inhibition {
                    seek_high: false,
                    seek_low: false,
                    avoid: false,
                },
            ),
        ];
        for (a, expect) in cases {
            assert_eq!(b.inhibition(a), expect, "{a:?}");
        }
        for a in Action::ALL {
            assert_eq!(().inhibition(a), Inhibition::default());
        }
    }
}
