//! The stiffness of a cut body has exactly the zero-energy modes of its
//! pieces. A 2 x 1 mm strip with a traction-free notch across it is two
//! free bodies: 6 rigid-body modes (2 translations and a rotation each).
//! One quadrature point per background cell gives 3 strain constraints per
//! cell, while near the notch every particle carries 4 degrees of freedom
//! (2 standard, 2 enriched): that rule leaves spurious zero-energy modes in
//! the enriched band (24 zero eigenvalues instead of 6 here), which grow
//! without bound under cohesive tractions. The default for cases that can
//! crack splits each cell into 2 x 2 quadrature cells (docs/decisions.md).

use cpm::solver::step::{internal_force, stress_pass, Kinematics};
use cpm::solver::{State, Stepper};
use nalgebra::{DMatrix, SMatrix, SVector};

fn strip(notch: bool, discretization: &str) -> String {
    let notch = if notch {
        "notches = [{ from = [0.001, -0.0001], to = [0.001, 0.0011] }]"
    } else {
        ""
    };
    format!(
        r#"
name = "modes"
[geometry]
shape = "rectangle"
width = 0.002
height = 0.001
{notch}
[discretization]
spacing = 2.5e-4
{discretization}
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.0
plane = "stress"
[cohesive]
law = "linear"
strength = 300e6
fracture_energy = 100.0
[time]
end = 1e-6
"#
    )
}

/// Eigenvalues of the mass-normalised linear stiffness (standard and
/// enriched degrees of freedom), ascending, over the largest.
fn spectrum(text: &str) -> Vec<f64> {
    let c = cpm::Case::from_text("modes.toml", text, &[]).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&c).unwrap_or_else(|e| panic!("{e}"));
    let mut s = State::initial(&model);
    let mut st = Stepper::new(&model, 1e-12);
    st.initialize(&mut s);
    let (n, nc) = (model.particles.len(), s.cracks.list.len());
    let ndof = 2 * (n + nc);
    let e = st.enrichment();
    let damage = vec![0.0; model.quadrature.len()];
    let mut pk1 = vec![SMatrix::<f64, 2, 2>::zeros(); model.quadrature.len()];
    let mut k = DMatrix::<f64>::zeros(ndof, ndof);
    for col in 0..ndof {
        let mut u = vec![SVector::<f64, 2>::zeros(); n];
        let mut ue = vec![SVector::<f64, 2>::zeros(); nc];
        if col < 2 * n {
            u[col / 2][col % 2] = 1.0;
        } else {
            ue[(col - 2 * n) / 2][col % 2] = 1.0;
        }
        stress_pass(
            &model,
            &u,
            Some((e, &ue)),
            &damage,
            &mut pk1,
            None,
            None,
            Kinematics::Linear,
        );
        for i in 0..n {
            let f = internal_force(&model, &pk1, i);
            k[(2 * i, col)] = f.x;
            k[(2 * i + 1, col)] = f.y;
        }
        for c in 0..nc {
            let mut f = SVector::<f64, 2>::zeros();
            for j in e.crack_offsets[c] as usize..e.crack_offsets[c + 1] as usize {
                f += pk1[e.crack_point[j] as usize] * e.crack_grad[j];
            }
            k[(2 * (n + c), col)] = f.x;
            k[(2 * (n + c) + 1, col)] = f.y;
        }
    }
    let mass = |dof: usize| {
        let p = if dof < 2 * n {
            dof / 2
        } else {
            s.cracks.list[(dof - 2 * n) / 2].particle as usize
        };
        model.particles.mass[p]
    };
    let a = DMatrix::from_fn(ndof, ndof, |i, j| {
        0.5 * (k[(i, j)] + k[(j, i)]) / (mass(i) * mass(j)).sqrt()
    });
    let mut w: Vec<f64> = a.symmetric_eigen().eigenvalues.iter().cloned().collect();
    w.sort_by(|x, y| x.total_cmp(y));
    let top = w[w.len() - 1];
    w.iter().map(|x| x / top).collect()
}

fn zero_modes(w: &[f64]) -> usize {
    w.iter().filter(|x| x.abs() < 1e-10).count()
}

#[test]
fn a_notched_strip_has_exactly_the_rigid_modes_of_its_two_halves() {
    for lattice in ["square", "hexagonal"] {
        let whole = spectrum(&strip(false, &format!("lattice = \"{lattice}\"")));
        let cut = spectrum(&strip(true, &format!("lattice = \"{lattice}\"")));
        let one_point = spectrum(&strip(true, &format!("lattice = \"{lattice}\"\ncell_division = 1")));
        let (z_whole, z_cut, z_one) = (zero_modes(&whole), zero_modes(&cut), zero_modes(&one_point));
        println!(
            "{lattice}: zero-energy modes whole {z_whole} (lowest elastic {:.2e} of the top), notched {z_cut} (lowest elastic {:.2e}); notched with one point per cell {z_one}",
            whole[z_whole], cut[z_cut]
        );
        assert_eq!(z_whole, 3, "{lattice}: the uncut strip has its 3 rigid modes");
        assert_eq!(
            z_cut, 6,
            "{lattice}: the notched strip has the 6 rigid modes of its halves"
        );
        // Why `cell_division = 2`: with one point per cell the enriched
        // region has spurious zero-energy modes beyond the halves' rigid ones.
        assert!(
            z_one > 6,
            "{lattice}: one point per cell leaves no spurious mode ({z_one} zero modes)"
        );
    }
}
