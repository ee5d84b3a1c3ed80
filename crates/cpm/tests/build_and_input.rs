//! The build: particles inside the body, volumes that sum to its area; and
//! the case reader never panics on mutated input.

mod common;

use cpm::stochastic::uniform;
use cpm::{build, Case};

fn shapes() -> Vec<(&'static str, String)> {
    vec![
        ("rectangle/square", "shape = \"rectangle\"\nwidth = 0.3\nheight = 0.17\norigin = [-0.1, 0.2]\n[discretization]\nspacing = 0.01".into()),
        ("rectangle/hexagonal", "shape = \"rectangle\"\nwidth = 0.3\nheight = 0.17\n[discretization]\nspacing = 0.01\nlattice = \"hexagonal\"".into()),
        ("annulus/polar", "shape = \"annulus\"\ninner_radius = 0.05\nouter_radius = 0.08\n[discretization]\nspacing = 0.005\nlattice = \"polar\"".into()),
        ("annulus/square", "shape = \"annulus\"\ninner_radius = 0.05\nouter_radius = 0.08\n[discretization]\nspacing = 0.005".into()),
        ("disc/polar/gauss2", "shape = \"disc\"\nradius = 0.1\n[discretization]\nspacing = 0.01\nlattice = \"polar\"\nquadrature = \"gauss2\"".into()),
        ("polygon+hole/hexagonal/jitter", "shape = \"polygon\"\nvertices = [[0.0, 0.0], [0.3, 0.0], [0.35, 0.2], [0.0, 0.25]]\nholes = [[[0.1, 0.1], [0.2, 0.1], [0.15, 0.15]]]\n[discretization]\nspacing = 0.01\nlattice = \"hexagonal\"\njitter = 0.3".into()),
    ]
}

#[test]
fn particles_lie_in_the_body_and_volumes_sum_to_its_area() {
    for (label, geometry) in shapes() {
        let text = format!(
            "name = \"b\"\nseed = 4\n[geometry]\n{geometry}\n[material]\ndensity = 1000.0\nyoungs_modulus = 1e9\npoisson_ratio = 0.2\n[time]\nend = 1e-4\n"
        );
        let case = common::case(&text);
        let model = build(&case).unwrap_or_else(|e| panic!("{label}: {e}"));
        let area = case.measure();
        let total: f64 = model.particles.volume.iter().sum();
        let weights: f64 = model.quadrature.weight.iter().sum();
        println!(
            "build {label}: {} particles, volume sum error {:.1e}",
            model.particles.len(),
            (total - area).abs() / area
        );
        assert!(
            (weights - area).abs() < 1e-12 * area,
            "{label}: weights {weights} vs area {area}"
        );
        assert!(
            (total - area).abs() < 1e-12 * area,
            "{label}: volumes {total} vs area {area}"
        );
        assert!(
            model.particles.volume.iter().all(|&v| v > 0.0),
            "{label}: a non-positive volume"
        );
        let tol = 1e-9 * model.spacing;
        assert!(
            model.particles.position.iter().all(|p| model.shape.contains(p, tol)),
            "{label}: a particle outside"
        );
    }
}

/// Mutates a case by deleting, duplicating or replacing bytes and splicing
/// in fragments of TOML; the reader must return Ok or Err (naming the
/// file), never panic. Returns how many of 3000 mutants stayed valid.
fn mutants_valid(base: &[u8]) -> usize {
    let fragments: [&[u8]; 12] = [
        b"=",
        b"[",
        b"]]",
        b"\"",
        b"-1e999",
        b"nan",
        b"[[boundary]]\n",
        b"{ x = ",
        b"\n[geometry]\n",
        b"0x",
        b"'''",
        b"\xff",
    ];
    let mut ok = 0;
    for k in 0..3000u64 {
        let mut bytes = base.to_vec();
        for m in 0..(1 + k % 4) {
            let r = |d: u64| uniform(17, k, m, d);
            let at = (r(0) * bytes.len() as f64) as usize;
            match (r(1) * 4.0) as u32 {
                0 => {
                    let n = ((r(2) * 20.0) as usize).min(bytes.len() - at);
                    bytes.drain(at..at + n);
                }
                1 => {
                    let f = fragments[(r(2) * fragments.len() as f64) as usize];
                    bytes.splice(at..at, f.iter().copied());
                }
                2 => {
                    if at < bytes.len() {
                        bytes[at] = (r(2) * 256.0) as u8;
                    }
                }
                _ => {
                    let end = (at + (r(2) * 40.0) as usize).min(bytes.len());
                    let copy = bytes[at..end].to_vec();
                    bytes.splice(at..at, copy);
                }
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        match Case::from_text("mutant.toml", &text, &[]) {
            Ok(_) => ok += 1,
            Err(e) => {
                // Refused with a message that names the file.
                let said = e.to_string();
                assert!(
                    said.contains("mutant.toml"),
                    "mutant {k}: the error does not name the file: {said}"
                );
            }
        }
    }
    ok
}

/// The default case (2D) and a 3D example, mutated.
#[test]
fn the_case_reader_never_panics_on_mutated_input() {
    for (label, base) in [
        ("the default case", cpm::case::DEFAULT_CASE),
        (
            "breathing-shell.toml (3D)",
            include_str!("../../../examples/breathing-shell.toml"),
        ),
    ] {
        let ok = mutants_valid(base.as_bytes());
        println!("mutated {label}: 3000 tried, {ok} still valid, none panicked");
        // Both paths ran: some mutants stay valid, most are refused.
        assert!(ok > 30 && ok < 1500, "{label}: {ok} of 3000 mutated cases valid");
    }
}

/// The guard's size of a case before building it (`run::estimate_size`)
/// and `cpm check`'s count of the built model (`run::plan`) agree within
/// a factor of 1.5 either way, for elastic cases (one point per cell) and
/// for cases that crack (four points per cell, and the enriched rows of a
/// body that fragments): a guard that knew the elastic plate's cost only
/// let a fracture case through at a third of its model's size.
#[test]
fn the_memory_guard_and_the_built_model_agree_on_a_case_size() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut cases = vec![(
        "default case".to_string(),
        Case::default_case(&[]).unwrap_or_else(|e| panic!("{e}")),
    )];
    for name in [
        "breathing-ring.toml",
        "b8-kalthoff-winkler.toml",
        "bar-wave.toml",
        "breathing-shell.toml",
    ] {
        let path = root.join(name);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cases.push((
            name.to_string(),
            Case::from_text(name, &text, &[]).unwrap_or_else(|e| panic!("{e}")),
        ));
    }
    for (name, case) in cases {
        let (_, guessed) = cpm::run::estimate_size(&case);
        let counted = if case.dimension == 3 {
            let model = cpm::model::build_solid(&case).unwrap_or_else(|e| panic!("{e}"));
            cpm::run::plan(&case, &model, 1).memory_bytes
        } else {
            let model = build(&case).unwrap_or_else(|e| panic!("{e}"));
            cpm::run::plan(&case, &model, 1).memory_bytes
        } as f64;
        let ratio = guessed / counted;
        println!("{name}: guessed {guessed:.3e} B, counted {counted:.3e} B, ratio {ratio:.2}");
        assert!(
            (1.0 / 1.5..=1.5).contains(&ratio),
            "{name}: the guard guesses {guessed:.3e} B, the built model counts {counted:.3e} B"
        );
    }
}
