//! Per-stage counters of a run: wall time, calls and the bytes of the
//! arrays each stage streams, so that claims about where a step spends its
//! time are measured (`cpm run --profile`, `summary.json` `profile`).
//!
//! Bytes are counted from the sizes of the arrays a stage reads and writes
//! once per call (each stored entry, point and particle array it touches,
//! counted once): a lower bound of its memory traffic. Dividing by the
//! stage's time gives the bandwidth it reached, to set against the
//! machine's (docs/performance.md).

use serde::Serialize;
use std::time::Instant;

/// A stage of the step or of the run loop around it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Pass 1: kick and drift of the standard and enriched degrees of
    /// freedom, prescribed velocities.
    KickDrift,
    /// Pass 2: strain, damage update and stress at every quadrature point.
    Stress,
    /// Pass 3: internal forces, loads and the second half kick of the
    /// standard degrees of freedom.
    Forces,
    /// Enriched internal forces (the crack-major gather).
    Enriched,
    /// The cohesive law at every cohesive point, its scatter onto the
    /// enriched degrees of freedom and their half kick.
    Cohesive,
    /// The crack criterion at every particle that may crack.
    CrackCheck,
    /// The cracking rules, insertion of the accepted cracks and the
    /// rebuild of the rows derived from the cracks.
    Insertion,
    /// The exchanges between ranks (bytes received).
    Exchange,
    /// History rows: energies, momentum.
    History,
    /// Fragment identification (for the history rows and snapshots).
    Fragments,
    /// Snapshots, checkpoints and the final report.
    Output,
}

impl Stage {
    /// Every stage, in the order of a step.
    pub const ALL: [Stage; 11] = [
        Stage::KickDrift,
        Stage::Stress,
        Stage::Forces,
        Stage::Enriched,
        Stage::Cohesive,
        Stage::CrackCheck,
        Stage::Insertion,
        Stage::Exchange,
        Stage::History,
        Stage::Fragments,
        Stage::Output,
    ];

    /// The stage's name in `summary.json` and on the console.
    pub fn name(self) -> &'static str {
        match self {
            Stage::KickDrift => "kick_drift",
            Stage::Stress => "stress_damage",
            Stage::Forces => "forces",
            Stage::Enriched => "enriched_forces",
            Stage::Cohesive => "cohesive",
            Stage::CrackCheck => "crack_check",
            Stage::Insertion => "insertion_rebuild",
            Stage::Exchange => "exchange",
            Stage::History => "history",
            Stage::Fragments => "fragments",
            Stage::Output => "output",
        }
    }
}

/// Accumulated counters per stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Profile {
    seconds: [f64; 11],
    bytes: [f64; 11],
    calls: [u64; 11],
}

/// One stage's counters, as written to `summary.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StageProfile {
    /// The stage ([`Stage::name`]).
    pub stage: &'static str,
    /// Times it ran.
    pub calls: u64,
    /// Wall time in it (s).
    pub seconds: f64,
    /// Its share of the time of all stages.
    pub share: f64,
    /// Bytes of the arrays it streamed, over all calls.
    pub bytes: f64,
    /// `bytes / seconds` (GB/s; 0 when it took no time).
    pub gigabytes_per_second: f64,
}

impl Profile {
    /// Adds a call of `stage` that started at `since` and streamed `bytes`.
    #[inline]
    pub fn add(&mut self, stage: Stage, since: Instant, bytes: usize) {
        self.add_seconds(stage, since.elapsed().as_secs_f64(), bytes);
    }

    /// Adds a call of `stage` that took `seconds` and streamed `bytes`.
    pub fn add_seconds(&mut self, stage: Stage, seconds: f64, bytes: usize) {
        let k = stage as usize;
        self.seconds[k] += seconds;
        self.bytes[k] += bytes as f64;
        self.calls[k] += 1;
    }

    /// Adds the time since `since` to the calls of `stage` made already (a
    /// wait that belongs to them, not a call of its own).
    pub fn extend(&mut self, stage: Stage, since: Instant) {
        self.seconds[stage as usize] += since.elapsed().as_secs_f64();
    }

    /// Adds another profile's counters to these.
    pub fn merge(&mut self, other: &Profile) {
        for k in 0..self.calls.len() {
            self.seconds[k] += other.seconds[k];
            self.bytes[k] += other.bytes[k];
            self.calls[k] += other.calls[k];
        }
    }

    /// Wall time of all stages (s).
    pub fn total_seconds(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// The counters of one stage: (calls, seconds, bytes).
    pub fn of(&self, stage: Stage) -> (u64, f64, f64) {
        let k = stage as usize;
        (self.calls[k], self.seconds[k], self.bytes[k])
    }

    /// The stages that ran, in step order.
    pub fn rows(&self) -> Vec<StageProfile> {
        let total = self.total_seconds();
        Stage::ALL
            .iter()
            .filter(|&&s| self.calls[s as usize] > 0)
            .map(|&s| {
                let (calls, seconds, bytes) = self.of(s);
                StageProfile {
                    stage: s.name(),
                    calls,
                    seconds,
                    share: if total > 0.0 { seconds / total } else { 0.0 },
                    bytes,
                    gigabytes_per_second: if seconds > 0.0 { bytes / seconds / 1e9 } else { 0.0 },
                }
            })
            .collect()
    }
}

/// Bytes of a slice's elements.
#[inline]
pub fn bytes_of<T>(v: &[T]) -> usize {
    std::mem::size_of_val(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_accumulate_and_shares_sum_to_one() {
        let mut p = Profile::default();
        let t = Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        p.add(Stage::Stress, t, 100);
        p.add(Stage::Stress, Instant::now(), 50);
        p.add(Stage::Output, t, 7);
        let rows = p.rows();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            (rows[0].stage, rows[0].calls, rows[0].bytes),
            ("stress_damage", 2, 150.0)
        );
        assert_eq!((rows[1].stage, rows[1].calls, rows[1].bytes), ("output", 1, 7.0));
        assert!(rows[0].seconds >= 2e-3 && rows[1].seconds >= 2e-3);
        let share: f64 = rows.iter().map(|r| r.share).sum();
        assert!((share - 1.0).abs() < 1e-12, "{share}");
        assert!((rows[0].gigabytes_per_second - 150.0 / rows[0].seconds / 1e9).abs() < 1e-18);
    }

    /// Calls added one by one and merged from another profile, a wait
    /// added to calls made already, and the rows: in step order, shares
    /// of the total, bandwidths, a stage that took no time at 0 GB/s and
    /// share 0, a profile that took no time at all without a NaN.
    #[test]
    fn counters_merge_extend_and_divide_into_rows() {
        let mut p = Profile::default();
        p.add_seconds(Stage::Output, 0.25, 400_000_000);
        p.add_seconds(Stage::Forces, 0.5, 1_000_000_000);
        p.add_seconds(Stage::Forces, 0.25, 500_000_000);
        p.add_seconds(Stage::History, 0.0, 10);
        assert_eq!(p.of(Stage::Forces), (2, 0.75, 1.5e9));
        assert_eq!(p.total_seconds(), 1.0);
        let mut q = Profile::default();
        q.add_seconds(Stage::Forces, 0.5, 0);
        q.add_seconds(Stage::KickDrift, 0.5, 3_000_000_000);
        p.merge(&q);
        assert_eq!(p.of(Stage::Forces), (3, 1.25, 1.5e9));
        assert_eq!(p.of(Stage::KickDrift), (1, 0.5, 3e9));
        assert_eq!(p.of(Stage::Output), (1, 0.25, 4e8));
        assert_eq!(p.of(Stage::Stress), (0, 0.0, 0.0));
        assert_eq!(q.of(Stage::Forces), (1, 0.5, 0.0));
        let rows = p.rows();
        let got: Vec<_> = rows
            .iter()
            .map(|r| (r.stage, r.calls, r.seconds, r.share, r.bytes, r.gigabytes_per_second))
            .collect();
        assert_eq!(
            got,
            vec![
                ("kick_drift", 1, 0.5, 0.25, 3e9, 6.0),
                ("forces", 3, 1.25, 0.625, 1.5e9, 1.2),
                ("history", 1, 0.0, 0.0, 10.0, 0.0),
                ("output", 1, 0.25, 0.125, 4e8, 1.6),
            ]
        );
        let t = Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        p.extend(Stage::Output, t);
        let (calls, seconds, bytes) = p.of(Stage::Output);
        assert!(
            calls == 1 && seconds >= 0.252 && bytes == 4e8,
            "{calls} {seconds} {bytes}"
        );
        let mut idle = Profile::default();
        idle.add_seconds(Stage::Exchange, 0.0, 8);
        let row = &idle.rows()[0];
        assert_eq!((row.stage, row.share, row.gigabytes_per_second), ("exchange", 0.0, 0.0));
        // Every stage its own name.
        let names: std::collections::BTreeSet<_> = Stage::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names.len(), Stage::ALL.len());
    }
}
