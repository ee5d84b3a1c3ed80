//! BENCHMARKS.md B11: the elastic solver in 3D. MLS consistency with the
//! 4-term basis near faces, edges and corners; the 3D patch test; a
//! velocity front in a bar (`nu = 0`) at the bar speed; a thin breathing
//! spherical shell that keeps its energy over 10 periods, its momentum at
//! round-off, and breathes at the membrane frequency
//! `omega = sqrt(2 E / (rho (1 - nu))) / R`.

mod common;

use cpm::case::TimeFunction;
use cpm::geometry::solid::VOXELS;
use cpm::geometry::{discretize_solid, Lattice, QuadratureRule, Solid, P3};
use cpm::material::Elastic;
use cpm::model::{Model, Prescribed};
use cpm::solver::{critical_time_step, deterministic_sum, State, Stepper};
use cpm::stochastic::uniform;
use nalgebra::Matrix3;

fn unit_box(origin: P3) -> Solid {
    Solid::Box {
        origin,
        size: P3::new(1.0, 0.8, 0.6),
    }
}

#[test]
fn mls_is_consistent_in_3d_inside_and_near_faces_edges_and_corners() {
    // Far from the origin, so that an unshifted basis would lose digits.
    let origin = P3::new(120.0, -45.0, 30.0);
    let spacing = 0.1;
    let size = P3::new(1.0, 0.8, 0.6);
    let e = 0.01 * spacing;
    let mut worst = [0.0f64; 4];
    let mut count = 0;
    for (lattice, jitter) in [
        (Lattice::Cubic, 0.0),
        (Lattice::Cubic, 0.3),
        (Lattice::FaceCentredCubic, 0.0),
    ] {
        let cloud = discretize_solid(
            &unit_box(origin),
            spacing,
            lattice,
            QuadratureRule::CellCentre,
            1,
            jitter,
            3,
        );
        for dilation in [1.6, 2.0, 3.0] {
            for k in 0..60u64 {
                let r = |c: u64| uniform(5, 9, k, c);
                // Inside, near a face, near an edge, near a corner.
                let u = P3::new(r(0), r(1), r(2));
                let at = match k % 4 {
                    0 => u,
                    1 => P3::new(e, u.y * size.y, u.z * size.z).component_div(&size),
                    2 => P3::new(e, size.y - e, u.z * size.z).component_div(&size),
                    _ => P3::new(size.x - e, e, size.z - e).component_div(&size),
                };
                let x = origin + at.component_mul(&size);
                let err = common::mls_errors(&cloud.particles, spacing, dilation, &x);
                for (w, v) in worst.iter_mut().zip(err) {
                    *w = w.max(v);
                }
                count += 1;
            }
        }
    }
    println!(
        "B11 MLS in 3D, {count} points: partition of unity {:.1e}, linear reproduction {:.1e}, gradient sum {:.1e}, gradient of X {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    for (name, w) in [
        "partition of unity",
        "linear reproduction",
        "gradient sum",
        "gradient of X",
    ]
    .iter()
    .zip(worst)
    {
        assert!(w < 1e-12, "{name}: {w:e}");
    }
}

#[test]
fn patch_test_gives_the_exact_uniform_strain_in_3d() {
    let g = Matrix3::new(1e-3, 2e-4, -5e-4, 3e-4, -2e-4, 1e-4, 4e-4, 0.0, 6e-4);
    let center = P3::new(0.5, 0.4, 0.3);
    for (solid, lattice, jitter) in [
        (unit_box(P3::zeros()), Lattice::Cubic, 0.0),
        (unit_box(P3::zeros()), Lattice::Cubic, 0.3),
        (unit_box(P3::zeros()), Lattice::FaceCentredCubic, 0.0),
        (Solid::Sphere { center, radius: 0.5 }, Lattice::Cubic, 0.0),
    ] {
        let m = common::solid_model(
            solid.clone(),
            0.1,
            lattice,
            jitter,
            Elastic::isotropic(1e9, 0.25, 1000.0),
        );
        // Fixed: the particles whose support reaches the surface; for a
        // curved body the voxelised surface of its cut cells, within half a
        // voxel's diagonal of the body's.
        let voxel = if matches!(solid, Solid::Box { .. }) {
            0.0
        } else {
            0.1 / VOXELS as f64
        };
        let reach = m.particles.support[0] + 0.5 * 3f64.sqrt() * voxel;
        let fixed: Vec<bool> = m
            .particles
            .position
            .iter()
            .map(|p| !solid.contains(p, -reach))
            .collect();
        let err = common::patch_test_error(&m, &g, &fixed);
        println!(
            "B11 patch test, {solid:?}, {lattice:?} lattice, jitter {jitter}: {} particles, max relative strain error {err:.2e}",
            m.particles.len()
        );
        assert!(err < 1e-6, "{solid:?}/{lattice:?}/{jitter}: strain error {err:e}");
    }
}

/// Steel-like bar: c = sqrt(2e11 / 8000) = 5000 m/s; 0.2 m long (200
/// spacings), 4 x 4 mm.
const C: f64 = 5000.0;
const L: f64 = 0.2;

fn bar() -> Model<3> {
    let solid = Solid::Box {
        origin: P3::zeros(),
        size: P3::new(L, 0.004, 0.004),
    };
    let mut m = common::solid_model(solid, 0.001, Lattice::Cubic, 0.0, Elastic::isotropic(2e11, 0.0, 8000.0));
    m.time_functions = vec![TimeFunction::Constant];
    m.prescribed = (0..m.particles.len() as u32)
        .filter(|&i| m.particles.position[i as usize].x.abs() < 1e-9)
        .map(|particle| Prescribed {
            particle,
            component: 0,
            velocity: 1.0,
            time_function: 0,
        })
        .collect();
    m
}

#[test]
fn velocity_front_travels_at_the_bar_speed_in_3d() {
    let m = bar();
    let dt = 0.4 * critical_time_step(&m, 300, 1e-4).dt_critical;
    let mut line: Vec<usize> = (0..m.particles.len())
        .filter(|&i| {
            let p = m.particles.position[i];
            (p.y - 0.002).abs() < 1e-9 && (p.z - 0.002).abs() < 1e-9
        })
        .collect();
    line.sort_by(|&a, &b| m.particles.position[a].x.total_cmp(&m.particles.position[b].x));
    assert!(line.len() > 200, "{} particles along the centreline", line.len());
    let speed = common::front_speed(&m, dt, &line, [0.3 * L / C, 0.7 * L / C], 0.5);
    let err = (speed - C).abs() / C;
    println!(
        "B11 3D bar, {} particles: front speed {speed:.2} m/s vs c = {C} m/s, relative error {err:.2e} (dt = {dt:.3e} s)",
        m.particles.len()
    );
    assert!(err < 0.01, "front speed {speed} m/s is {:.2} % off c", 100.0 * err);
}

#[test]
fn a_thin_spherical_shell_breathes_at_the_membrane_frequency_and_keeps_its_energy() {
    // Alumina-like; mean radius 10.5 thicknesses, 3 spacings thick, on the
    // face-centred lattice (the cubic one at dilation 2 leaves too few
    // particles off the plane of the grid near the poles, where the shell
    // is tangent to it: a singular moment matrix) and on the polar one
    // (spherical layers on the inner, middle and outer surfaces).
    for lattice in [Lattice::FaceCentredCubic, Lattice::Polar] {
        breathe(lattice);
    }
}

fn breathe(lattice: Lattice) {
    let (e, nu, rho) = (275e9, 0.25, 2750.0);
    let spacing = 1e-4;
    let t = 2.0 * spacing;
    let r = 10.5 * t;
    let center = P3::zeros();
    let solid = Solid::SphericalShell {
        center,
        inner_radius: r - 0.5 * t,
        outer_radius: r + 0.5 * t,
    };
    let mut m = common::solid_model(solid, spacing, lattice, 0.0, Elastic::isotropic(e, nu, rho));
    let rate = 1e3;
    m.initial_velocity = m.particles.position.iter().map(|x| (x - center) * rate).collect();
    let omega = (2.0 * e / (rho * (1.0 - nu))).sqrt() / r;
    let period = 2.0 * std::f64::consts::PI / omega;
    let dt = 0.4 * critical_time_step(&m, 300, 1e-4).dt_critical;
    let steps = (10.0 * period / dt).ceil() as u64;
    let mut s = State::initial(&m);
    let mut st = Stepper::new(&m, dt);
    st.initialize(&mut s);
    let mass = &m.particles.mass;
    let e0 = st.energy(&s).total;
    let p0 = st.momentum(&s);
    let scale = deterministic_sum(mass.len(), |i| mass[i] * s.v[i].norm());
    let total_mass = deterministic_sum(mass.len(), |i| mass[i]);
    // Mass-weighted mean radial displacement; its zero crossings after t = 0
    // are half periods apart.
    let radial = |s: &State<3>| {
        deterministic_sum(mass.len(), |i| {
            let x = m.particles.position[i] - center;
            mass[i] * s.u[i].dot(&x) / x.norm()
        }) / total_mass
    };
    let mut worst: f64 = 0.0;
    let mut crossings = Vec::new();
    let mut last = (0.0, 0.0);
    for k in 0..steps {
        st.step(&mut s);
        let ur = radial(&s);
        if k > 0 && last.1 * ur < 0.0 {
            crossings.push(last.0 + (s.time - last.0) * last.1 / (last.1 - ur));
        }
        last = (s.time, ur);
        if k % 10 == 0 || k + 1 == steps {
            worst = worst.max((st.energy(&s).total - e0).abs() / e0);
        }
    }
    let dp = (st.momentum(&s) - p0).norm() / scale;
    assert!(crossings.len() >= 10, "{} zero crossings", crossings.len());
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let measured = std::f64::consts::PI / half;
    let err = (measured - omega).abs() / omega;
    println!(
        "B11 breathing shell, {lattice:?} lattice, {} particles, {steps} steps (10 periods): omega {measured:.5e} vs {omega:.5e} rad/s ({:+.2} %), energy deviation {worst:.2e}, momentum drift {dp:.2e}",
        m.particles.len(),
        100.0 * (measured - omega) / omega
    );
    assert!(err < 0.02, "breathing frequency {:.2} % off", 100.0 * err);
    assert!(worst < 0.005, "energy drifted by {:.3} %", 100.0 * worst);
    assert!(dp < 1e-12, "momentum changed by {dp:e} of sum m|v|");
}

/// A traction on the left face of the 3D bar (`nu = 0`) pulls a step wave
/// into it: behind the front the particles move at `t / (rho c)`; the
/// nodal loads add up to the traction times the face's area.
#[test]
fn a_face_traction_sends_a_step_wave_of_the_right_speed_and_adds_up_to_its_force() {
    let text = r#"
name = "traction-bar"
dimension = 3
[geometry]
shape = "box"
width = 0.2
height = 0.004
depth = 0.004
[discretization]
spacing = 0.001
[material]
density = 8000.0
youngs_modulus = 2e11
poisson_ratio = 0.0
[[boundary]]
region = { face = "left" }
traction = [-1e6, 0.0, 0.0]
[time]
end = 2e-5
"#;
    let case = cpm::Case::from_text("traction.toml", text, &[]).unwrap_or_else(|e| panic!("{e}"));
    let m = cpm::model::build_solid(&case).unwrap_or_else(|e| panic!("{e}"));
    let total: P3 = m.loads.iter().map(|l| l.force).sum();
    let want = -1e6 * 0.004 * 0.004;
    assert!(
        ((total.x - want) / want).abs() < 1e-12 && total.yz().norm() < 1e-12 * want.abs(),
        "loads sum to {total}, want [{want}, 0, 0]"
    );
    let dt = 0.4 * critical_time_step(&m, 300, 1e-4).dt_critical;
    let mut s = State::initial(&m);
    let mut st = Stepper::new(&m, dt);
    st.initialize(&mut s);
    while s.time < 0.6 * L / C {
        st.step(&mut s);
    }
    // Behind the front (at 0.6 L), away from the loaded end: 0.1 L to 0.4 L.
    let behind: Vec<f64> = (0..m.particles.len())
        .filter(|&i| (0.1 * L..0.4 * L).contains(&m.particles.position[i].x))
        .map(|i| s.v[i].x)
        .collect();
    let mean = behind.iter().sum::<f64>() / behind.len() as f64;
    let expect = -1e6 / (8000.0 * C);
    let err = (mean - expect).abs() / expect.abs();
    println!(
        "B11 traction bar: loads sum {:.6e} N (want {want:.6e}); velocity behind the front {mean:.5e} m/s vs t/(rho c) = {expect:.5e} ({:+.2} %)",
        total.x,
        100.0 * (mean - expect) / expect.abs()
    );
    assert!(err < 0.02, "velocity behind the front {:.2} % off", 100.0 * err);
}

/// A pressure on a sphere's surface: the nodal loads have no net force and
/// push inward with the pressure times the area, `sum_I f_I . e_r = -p 4 pi R^2`
/// (to the spread of the loads over particles near, not on, the surface).
#[test]
fn a_pressure_on_a_sphere_pushes_inward_with_no_net_force() {
    let text = r#"
name = "pressed-sphere"
dimension = 3
[geometry]
shape = "sphere"
radius = 0.01
[discretization]
spacing = 0.001
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.25
[[boundary]]
region = { face = "outer" }
pressure = 1e6
[time]
end = 1e-6
"#;
    let case = cpm::Case::from_text("pressure.toml", text, &[]).unwrap_or_else(|e| panic!("{e}"));
    let m = cpm::model::build_solid(&case).unwrap_or_else(|e| panic!("{e}"));
    let area = 4.0 * std::f64::consts::PI * 0.01f64.powi(2);
    let net: P3 = m.loads.iter().map(|l| l.force).sum();
    let radial: f64 = m
        .loads
        .iter()
        .map(|l| {
            let x = m.particles.position[l.particle as usize];
            l.force.dot(&(x / x.norm()))
        })
        .sum();
    println!(
        "B11 pressed sphere: net force {:.2e} N of p A = {:.4e} N; radial sum {radial:.5e} N ({:+.2} %)",
        net.norm(),
        1e6 * area,
        100.0 * (-radial - 1e6 * area) / (1e6 * area)
    );
    assert!(net.norm() < 1e-9 * 1e6 * area, "net force {net}");
    assert!(
        radial < 0.0 && (-radial - 1e6 * area).abs() < 0.02 * 1e6 * area,
        "radial sum {radial}"
    );
}
