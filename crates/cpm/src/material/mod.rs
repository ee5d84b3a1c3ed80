//! Constitutive models. The bulk is isotropic elasticity (St. Venant-Kirchhoff
//! in the total Lagrangian step); damage and cohesive laws join here.

pub mod damage;
pub mod elastic;

pub use elastic::Elastic;
