//! `--stats`: the oracle's pipeline statistics per draw and per pass.

use skyrast::{DrawStats, Pass, PipelineStatistics, Scene};

/// Prints every draw's statistics with its pass, then each pass's totals.
pub(crate) fn print_stats(scene: &Scene, draws: &[DrawStats]) {
    for d in draws {
        eprintln!("{:<12} {:<44} {}", d.id.pass.name(), d.id.label(scene), d.stats);
    }
    let mut passes: Vec<Pass> = draws.iter().map(|d| d.id.pass).collect();
    passes.sort();
    passes.dedup();
    for pass in passes {
        let mut total = PipelineStatistics::default();
        for d in draws.iter().filter(|d| d.id.pass == pass) {
            total += d.stats;
        }
        eprintln!("{:<12} {:<44} {}", pass.name(), "(pass total)", total);
    }
}
