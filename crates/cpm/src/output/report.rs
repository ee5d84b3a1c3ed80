//! `report.md` of a run: the figures of `summary.json` as tables beside
//! the pictures, and the pictures themselves (`final_state.png`,
//! `fragment_sizes.png`).

use super::pictures;
use super::plot::{write_picture, Picture, PictureError};
use super::summary::Summary;
use super::{write_atomic, OutputError};
use std::fmt::Write as _;
use std::path::Path;

/// Picture of the final state.
pub const FINAL_STATE_PNG: &str = "final_state.png";
/// Picture of the fragment size distribution.
pub const SIZES_PNG: &str = "fragment_sizes.png";
/// Picture of the energies (and, with fracture, fragments and cracked
/// particles) against time.
pub const HISTORY_PNG: &str = "history.png";

/// Appends a Markdown table (header, rule, rows) and a blank line.
pub fn table(r: &mut String, head: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(r, "| {} |", head.join(" | "));
    let _ = writeln!(r, "|{}", "---|".repeat(head.len()));
    for row in rows {
        let _ = writeln!(r, "| {} |", row.join(" | "));
    }
    r.push('\n');
}

/// Writes the pictures and `report.md` of a finished run into `out`:
/// `final_state` is the picture of the final state; `min_particles`
/// the smallest fragment counted in sizes, given when the run had a
/// fracture model.
pub fn write(
    final_state: Result<Picture, PictureError>,
    min_particles: Option<usize>,
    summary: &Summary,
    out: &Path,
) -> Result<(), OutputError> {
    let (fracture, min) = (min_particles.is_some(), min_particles.unwrap_or(1));
    write_picture(&out.join(FINAL_STATE_PNG), final_state)?;
    let sizes = summary
        .fragments
        .as_ref()
        .and_then(|f| pictures::size_distribution(f, &format!("{}: fragment sizes", summary.case)));
    let with_sizes = sizes.is_some();
    if let Some(picture) = sizes {
        write_picture(&out.join(SIZES_PNG), picture)?;
    }
    // history.png from the history the run wrote (whole rows only).
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap_or_default();
    if let Some(picture) = pictures::history(&history, fracture, &summary.case) {
        write_picture(&out.join(HISTORY_PNG), picture)?;
    }
    let g = |x: f64| format!("{x:.4e}");
    let mut r = String::new();
    let _ = writeln!(r, "# Run `{}`\n", summary.case);
    let steps = match summary.dt_after {
        Some(after) => format!("of {} s, then of {} s (`dt_until`),", g(summary.dt), g(after)),
        None => format!("of {} s", g(summary.dt)),
    };
    let _ = writeln!(
        r,
        "{} particles, {} quadrature points, {} steps {steps} to t = {} s; {:.2} s wall time on {} thread(s){} ({:.3e} particle-steps/s).\n",
        summary.particles,
        summary.quadrature_points,
        summary.steps,
        g(summary.time),
        summary.wall_seconds,
        summary.threads,
        if summary.ranks > 1 {
            format!(" x {} ranks", summary.ranks)
        } else {
            String::new()
        },
        summary.particle_steps_per_second
    );
    let _ = writeln!(r, "![final state]({FINAL_STATE_PNG})\n");
    let _ = writeln!(r, "![history]({HISTORY_PNG})\n");
    let e = &summary.energy;
    let per = if summary.dimension == 3 {
        "J"
    } else {
        "J per m of thickness"
    };
    let _ = writeln!(r, "## Energy ({per})\n");
    table(
        &mut r,
        &[
            "kinetic",
            "strain",
            "external work",
            "dissipated (cohesive)",
            "dissipated (damage)",
            "balance error",
        ],
        &[vec![
            g(e.kinetic),
            g(e.strain),
            g(e.external_work),
            g(e.dissipated_cohesive),
            g(e.dissipated_damage),
            format!("{:.2e}", e.balance_error),
        ]],
    );
    if let Some(c) = &summary.cracks {
        let _ = writeln!(r, "## Cracks\n");
        table(
            &mut r,
            &[
                "cracked particles",
                "by the notches",
                "nucleations",
                "propagations",
                "cut (enriched, not cracked)",
                "fully open pieces",
                "crack length (m)",
                "fully open length (m)",
                "dissipated, fully open (J/m)",
                "dissipated, partly open (J/m)",
                "dissipated / (G_f x open length)",
            ],
            &[vec![
                c.cracked_particles.to_string(),
                c.notched.to_string(),
                c.nucleations.to_string(),
                c.propagations.to_string(),
                c.cut.to_string(),
                c.fully_open_segments.to_string(),
                g(c.crack_length),
                g(c.open_length),
                g(c.dissipated_open),
                g(c.dissipated_partly_open),
                c.dissipated_over_open.map_or("-".to_string(), |r| format!("{r:.3}")),
            ]],
        );
        if !c.branch_points.is_empty() {
            let _ = writeln!(r, "Tips split (tip branching):\n");
            let rows: Vec<Vec<String>> = c
                .branch_points
                .iter()
                .map(|b| vec![g(b[0]), g(b[1]), g(b[2])])
                .collect();
            table(&mut r, &["x (m)", "y (m)", "time (s)"], &rows);
        }
    }
    if let Some(f) = &summary.fragments {
        let _ = writeln!(r, "## Fragments\n");
        let with_min = format!("with >= {min} particles");
        table(
            &mut r,
            &[
                "pieces",
                &with_min,
                "mean equivalent diameter (m)",
                "median equivalent diameter (m)",
                "mean arc length (m)",
                "median arc length (m)",
                "largest mass fraction",
            ],
            &[vec![
                f.count.to_string(),
                f.count_min_particles.to_string(),
                g(f.mean_equivalent_diameter),
                g(f.median_equivalent_diameter),
                f.mean_arc_length.map_or("-".into(), g),
                f.median_arc_length.map_or("-".into(), g),
                format!("{:.3}", f.largest_mass_fraction),
            ]],
        );
        if let Some(fit) = &f.size_fits {
            let _ = writeln!(
                r,
                "Size fits (maximum likelihood; KS = Kolmogorov-Smirnov distance): Rayleigh sigma {} m (KS {:.3}); Weibull shape {:.3}, scale {} m (KS {:.3}).\n",
                g(fit.rayleigh_sigma),
                fit.rayleigh_ks,
                fit.weibull_shape,
                g(fit.weibull_scale),
                fit.weibull_ks
            );
        }
        if let Some(w) = pictures::too_few_for_a_fit(f) {
            let _ = writeln!(r, "**Warning: {w}.**\n");
        }
        if with_sizes {
            let _ = writeln!(r, "![fragment sizes]({SIZES_PNG})\n");
        }
    }
    if let Some(l) = &summary.laws {
        let _ = writeln!(r, "## Analytic laws\n");
        let _ = writeln!(
            r,
            "Strain rate {} /s, normalised rate e = {:.3}, s0 = {} m.\n",
            g(l.strain_rate),
            l.normalised_rate,
            g(l.s0)
        );
        let count = summary.fragments.as_ref().map_or(0, |f| f.count_min_particles);
        let simulated = if summary.fragments.as_ref().is_some_and(|f| f.mean_arc_length.is_some()) {
            "simulated (mean arc length)"
        } else {
            "simulated (mean equivalent diameter)"
        };
        let mut rows = vec![vec![simulated.to_string(), g(l.simulated_mean_size), count.to_string()]];
        for (name, s) in l.sizes() {
            let n = l.count(s).map_or("-".to_string(), |n| format!("{n:.0}"));
            rows.push(vec![name.to_string(), g(s), n]);
        }
        if let Some(c) = &l.chain {
            rows.push(vec![
                "1D cohesive chain at the same time".to_string(),
                g(c.mean_arc_length),
                c.fragments.to_string(),
            ]);
        }
        table(&mut r, &["", "mean size (m)", "fragments"], &rows);
        for n in &l.notes {
            let _ = writeln!(r, "Note: {n}.\n");
        }
    }
    write_atomic(&out.join("report.md"), r.as_bytes())
}
