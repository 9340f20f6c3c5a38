//! The task and seed selection shared by the benches that run the ten
//! tasks over seeds (`bench recordings`, `bench segmentation`, `bench tasks`),
//! and the depth model their recordings are rendered with.

use crate::synth;

#[derive(clap::Args, Debug, Clone)]
pub struct TaskSeeds {
    /// Tasks to run (default: the ten of examples/TASKS.md).
    #[arg(long = "task")]
    pub tasks: Vec<String>,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Seeds per task.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    #[command(flatten)]
    pub depth: super::scene::DepthNoiseArg,
}

impl TaskSeeds {
    /// The tasks asked for (each once, in the order first named), or all ten.
    pub fn tasks(&self) -> Vec<String> {
        if self.tasks.is_empty() {
            synth::TASKS.iter().map(|t| t.to_string()).collect()
        } else {
            let mut tasks = self.tasks.clone();
            keep_first(&mut tasks);
            tasks
        }
    }

    /// The depth model of the recordings.
    pub fn depth_noise(&self) -> synth::DepthNoise {
        self.depth.depth_noise
    }

    /// The seeds of every task.
    pub fn seed_range(&self) -> std::ops::Range<u64> {
        self.first_seed..self.first_seed.saturating_add(self.seeds)
    }
}

/// Drops every repeat of a task, keeping the first.
pub fn keep_first(tasks: &mut Vec<String>) {
    let mut seen = std::collections::HashSet::new();
    tasks.retain(|t| seen.insert(t.clone()));
}
