//! The parameters of the cracking rules: which criterion starts a crack
//! and how an existing crack grows (MODEL.md 4.2, 4.4), read from
//! `[initiation]`, and the mass the cracks' enriched degrees of freedom
//! carry (`[discretization] enriched_mass`).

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

/// The mass of an enriched degree of freedom (`[discretization]
/// enriched_mass`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnrichedMass {
    /// Row-sum lumped, `m~ = m_I` (since `psi^2 = 1`), uncoupled from the
    /// particle's standard degree of freedom.
    #[default]
    Lumped,
    /// The particle's and its one enrichment's 2 x 2 block
    /// `[[m_I, m_c], [m_c, m_I]]`, with the coupling `m_c = int rho psi N_I`
    /// (the row-sum of the consistent coupling): the kinetic energy of a
    /// field that one side of the crack carries is then that side's, not
    /// half of it (docs/fragmentation.md, "The enriched mass").
    Block,
}
