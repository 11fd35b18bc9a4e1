//! Contacts turned off between two rigid bodies of the character beyond the parent–child rule
//! that rapier applies by itself: the character's `contact_exclusions` (MJCF's
//! `<contact><exclude>`), and a body and its nearest ancestor with shapes where massless
//! links lie between them (a chain of hinges is one body in the file, whose parent never
//! touches it). Characters without either step without a filter.

use rapier3d::prelude::{PairFilterContext, PhysicsHooks, RigidBodyHandle, SolverFlags};

/// The rigid-body pairs that never touch.
#[derive(Clone, Debug, Default)]
pub struct ContactFilter {
    /// Pairs, each ordered by handle.
    pairs: Vec<(RigidBodyHandle, RigidBodyHandle)>,
}

impl ContactFilter {
    /// A filter for these pairs (in any order; a body paired with itself is left out).
    pub fn new(pairs: impl IntoIterator<Item = (RigidBodyHandle, RigidBodyHandle)>) -> Self {
        let mut out: Vec<_> = pairs
            .into_iter()
            .filter(|(a, b)| a != b)
            .map(|(a, b)| ordered(a, b))
            .collect();
        out.sort_by_key(|&(a, b)| (a.into_raw_parts(), b.into_raw_parts()));
        out.dedup();
        Self { pairs: out }
    }

    /// Whether there is nothing to filter.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Whether `body` is in a pair (its colliders then ask the filter).
    pub fn involves(&self, body: RigidBodyHandle) -> bool {
        self.pairs.iter().any(|&(a, b)| a == body || b == body)
    }

    fn excludes(&self, a: RigidBodyHandle, b: RigidBodyHandle) -> bool {
        self.pairs.contains(&ordered(a, b))
    }
}

fn ordered(a: RigidBodyHandle, b: RigidBodyHandle) -> (RigidBodyHandle, RigidBodyHandle) {
    if a.into_raw_parts() <= b.into_raw_parts() {
        (a, b)
    } else {
        (b, a)
    }
}

impl PhysicsHooks for ContactFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext<'_>) -> Option<SolverFlags> {
        match (context.rigid_body1, context.rigid_body2) {
            (Some(a), Some(b)) if self.excludes(a, b) => None,
            _ => Some(SolverFlags::default()),
        }
    }

    fn filter_intersection_pair(&self, _: &PairFilterContext<'_>) -> bool {
        true
    }
}
