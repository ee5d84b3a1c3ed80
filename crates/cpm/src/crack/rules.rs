//! The parameters of the cracking rules: which criterion starts a crack
//! and how an existing crack grows (MODEL.md 4.2, 4.4), read from
//! `[initiation]`.

/// Crack initiation criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// Loss of material stability: `min_n det Q(n) <= 0` on the non-local strain.
    Stability,
    /// Non-local maximum principal stress reaches the particle's strength.
    Rankine,
}

/// How an existing crack grows (`[initiation] propagation`, MODEL.md 4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Propagation {
    /// Any particle with a cracked or cut neighbour that meets the
    /// criterion continues the crack, in its own principal direction
    /// (snapped onto a near-parallel neighbour's line).
    #[default]
    Neighbour,
    /// Crack-tip rule: a particle within two support radii ahead of a free
    /// crack tip cracks when the normal stress across the ray from the tip
    /// through it reaches its strength, and its segment starts at the tip
    /// along that ray; a particle beside a crack does not crack; elsewhere
    /// the criterion nucleates new cracks.
    Tip,
}
