//! Helpers shared by the validation tests.
#![allow(dead_code)]

use cpm::dim::{Dim, Dimension};
use cpm::geometry::{discretize_solid, Lattice, QuadratureRule, Solid};
use cpm::material::Elastic;
use cpm::run::{plan, Plan};
use cpm::solver::step::{displacement_gradient, internal_force, stress_pass, Kinematics};
use cpm::{build, Case, Model};
use nalgebra::{SMatrix, SVector};

/// Reads a case from TOML text, panicking with the rendered errors.
pub fn case(text: &str) -> Case {
    match Case::from_text("test.toml", text, &[]) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

/// Case overrides from the environment variable `var`, as
/// `key=value;key=value` (for the studies the docs rerun through a test).
pub fn sets_from_env(var: &str) -> Vec<String> {
    std::env::var(var)
        .map(|v| v.split(';').filter(|s| !s.is_empty()).map(str::to_string).collect())
        .unwrap_or_default()
}

/// Builds the model and the plan of a case.
pub fn model(text: &str) -> (Case, Model<2>, Plan) {
    let c = case(text);
    let m = build(&c).unwrap_or_else(|e| panic!("{e}"));
    let p = plan(&c, &m, 1);
    (c, m, p)
}

/// A fresh state of `model`, initialised and stepped to the end of `plan`,
/// with its stepper.
pub fn run_to_end<'m>(model: &'m Model<2>, plan: &Plan) -> (cpm::solver::State<2>, cpm::solver::Stepper<'m, 2>) {
    let (s, st, _) = run_tracking_peak(model, plan, |_, _| 0.0);
    (s, st)
}

/// As [`run_to_end`], also returning the largest value of `f` sampled
/// every 20 steps (a peak energy, say).
pub fn run_tracking_peak<'m>(
    model: &'m Model<2>,
    plan: &Plan,
    f: impl Fn(&cpm::solver::Stepper<'m, 2>, &cpm::solver::State<2>) -> f64,
) -> (cpm::solver::State<2>, cpm::solver::Stepper<'m, 2>, f64) {
    let mut s = cpm::solver::State::initial(model);
    let mut st = cpm::solver::Stepper::scheduled(model, plan.schedule);
    st.initialize(&mut s);
    let mut peak = f64::NEG_INFINITY;
    for k in 0..plan.steps {
        st.step(&mut s);
        if k % 20 == 0 {
            peak = peak.max(f(&st, &s));
        }
    }
    (s, st, peak)
}

/// The particle nearest to `(x, y)`.
pub fn nearest(model: &cpm::Model<2>, x: f64, y: f64) -> usize {
    let p = nalgebra::Vector2::new(x, y);
    (0..model.particles.len())
        .min_by(|&a, &b| {
            let (da, db) = (
                (model.particles.position[a] - p).norm(),
                (model.particles.position[b] - p).norm(),
            );
            da.total_cmp(&db)
        })
        .expect("particles")
}

/// Patch test: the `fixed` particles (those whose support reaches the
/// boundary, so that `N_I != 0` there) carry the linear field `u = G X`;
/// the rest are solved for static equilibrium by conjugate gradients on the
/// stiffness operator. Returns the worst relative error of the symmetric
/// strain over all quadrature points.
pub fn patch_test_error<const D: usize>(model: &Model<D>, g: &SMatrix<f64, D, D>, fixed: &[bool]) -> f64
where
    Dim: Dimension<D>,
{
    let pos = &model.particles.position;
    let n = pos.len();
    assert!(fixed.iter().filter(|f| !**f).count() > 20, "too few free particles");
    let nq = model.quadrature.len();
    let damage = vec![0.0; nq];
    let mut pk1 = vec![SMatrix::<f64, D, D>::zeros(); nq];
    let mut apply = |x: &[SVector<f64, D>]| -> Vec<SVector<f64, D>> {
        stress_pass(model, x, None, &damage, &mut pk1, None, None, Kinematics::Linear);
        (0..n).map(|i| internal_force(model, &pk1, i)).collect()
    };
    let exact: Vec<SVector<f64, D>> = pos.iter().map(|p| g * p).collect();
    // Free part: K_ff u_f = -K_fp u_p.
    let mut u: Vec<SVector<f64, D>> = (0..n)
        .map(|i| if fixed[i] { exact[i] } else { SVector::zeros() })
        .collect();
    let mask = |v: &mut Vec<SVector<f64, D>>| {
        for i in 0..n {
            if fixed[i] {
                v[i] = SVector::zeros();
            }
        }
    };
    let mut r: Vec<SVector<f64, D>> = apply(&u).into_iter().map(|f| -f).collect();
    mask(&mut r);
    let mut p = r.clone();
    let dot = |a: &[SVector<f64, D>], b: &[SVector<f64, D>]| (0..n).map(|i| a[i].dot(&b[i])).sum::<f64>();
    let mut rr = dot(&r, &r);
    let rr0 = rr;
    let mut iters = 0;
    while rr > 1e-30 * rr0 && iters < 5000 {
        iters += 1;
        let mut kp = apply(&p);
        mask(&mut kp);
        let alpha = rr / dot(&p, &kp);
        for i in 0..n {
            u[i] += p[i] * alpha;
            r[i] -= kp[i] * alpha;
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        rr = rr_new;
        for i in 0..n {
            p[i] = r[i] + p[i] * beta;
        }
    }
    assert!(rr <= 1e-28 * rr0, "CG did not converge in {iters} iterations");
    let want = (g + g.transpose()) * 0.5;
    (0..nq)
        .map(|q| {
            let hq = displacement_gradient(model, &u, q);
            ((hq + hq.transpose()) * 0.5 - want).abs().max() / want.abs().max()
        })
        .fold(0.0, f64::max)
}

/// A 3D model of `solid` (cell-centre rule, one cell per spacing, dilation
/// 2, seed 7), without loads.
pub fn solid_model(solid: Solid, spacing: f64, lattice: Lattice, jitter: f64, m: Elastic) -> Model<3> {
    let cloud = discretize_solid(&solid, spacing, lattice, QuadratureRule::CellCentre, 1, jitter, 7);
    cpm::model::assemble::<3>("b11", 7, solid, cloud, 2.0, m).unwrap_or_else(|e| panic!("{e}"))
}

/// x where the centreline velocity first reaches `level`, scanning from the
/// undisturbed end back towards the loaded end, interpolated linearly.
pub fn front_position(x: &[f64], v: &[f64], level: f64) -> f64 {
    for k in (0..x.len() - 1).rev() {
        if v[k] >= level {
            let t = (v[k] - level) / (v[k] - v[k + 1]);
            return x[k] + t * (x[k + 1] - x[k]);
        }
    }
    panic!("no front found");
}

/// Worst relative errors, at `x`, of partition of unity, linear
/// reproduction, the gradients' sum and the gradient of the linear field,
/// for MLS on `pts` with supports of `dilation` spacings.
pub fn mls_errors<const D: usize>(
    pts: &[SVector<f64, D>],
    spacing: f64,
    dilation: f64,
    x: &SVector<f64, D>,
) -> [f64; 4] {
    let h = dilation * spacing;
    let support = vec![h; pts.len()];
    let cl = cpm::neighbours::CellList::new(pts, h);
    let mut cand = Vec::new();
    cl.query(x, h, &mut cand);
    let mut row = cpm::mls::MlsRow::<D>::default();
    cpm::mls::evaluate(x, &cand, pts, &support, spacing, &mut row).unwrap_or_else(|e| panic!("MLS at {x}: {e}"));
    let (mut sum_n, mut lin, mut sum_g, mut glin) = (
        0.0,
        SVector::<f64, D>::zeros(),
        SVector::<f64, D>::zeros(),
        SMatrix::<f64, D, D>::zeros(),
    );
    for (k, &i) in row.neighbours.iter().enumerate() {
        let d = pts[i as usize] - x;
        sum_n += row.values[k];
        lin += d * row.values[k];
        sum_g += row.gradients[k];
        glin += d * row.gradients[k].transpose();
    }
    [
        (sum_n - 1.0).abs(),
        lin.norm() / h,
        sum_g.norm() * h,
        (glin - SMatrix::<f64, D, D>::identity()).abs().max(),
    ]
}

/// The speed (m/s) of the velocity front along `line` (particles sorted by
/// x): the front (where `v_x` reaches `level`) is located at the two
/// `times` (s) of a run of `model` with step `dt` from rest.
pub fn front_speed<const D: usize>(model: &Model<D>, dt: f64, line: &[usize], times: [f64; 2], level: f64) -> f64
where
    Dim: Dimension<D>,
{
    let xs: Vec<f64> = line.iter().map(|&i| model.particles.position[i][0]).collect();
    let mut state = cpm::solver::State::initial(model);
    let mut stepper = cpm::solver::Stepper::new(model, dt);
    stepper.initialize(&mut state);
    let mut samples = Vec::new();
    for target in times {
        while state.time < target - 0.5 * dt {
            stepper.step(&mut state);
        }
        let vs: Vec<f64> = line.iter().map(|&i| state.v[i][0]).collect();
        samples.push((state.time, front_position(&xs, &vs, level)));
    }
    (samples[1].1 - samples[0].1) / (samples[1].0 - samples[0].0)
}
