//! The bench's tasks: the ten of examples/TASKS.md and the two long-horizon
//! demos, with the instruction each is given and where its program lives.

use std::path::{Path, PathBuf};

/// Task stem and instruction (examples/TASKS.md; the demos from the paper).
pub const INSTRUCTIONS: &[(&str, &str)] = &[
    ("hammer_nail", "Hammer the nail."),
    ("find_scissors", "Find scissors for me."),
    ("press_button", "Press the button with the stick."),
    ("open_drawer", "Open the drawer."),
    ("pour_water", "Pour water from kettle to funnel."),
    ("eraser_drawer", "Put eraser into the drawer."),
    ("flower_vase", "Put flowers into the vase."),
    ("glasses_shelf", "Put glasses onto the shelf."),
    ("spoon_cup", "Put spoon into the cup."),
    ("sweep_nuts", "Select a tool to sweep nuts aside."),
    ("pour_over_coffee", "Make pour-over coffee."),
    ("romantic_table", "Set up a romantic table."),
];

pub use crate::sim::judge::LONG_HORIZON;

/// The instruction of a task.
pub fn instruction(task: &str) -> Option<&'static str> {
    INSTRUCTIONS
        .iter()
        .find(|(t, _)| *t == task)
        .map(|(_, i)| *i)
}

/// The reference program of a task in the examples folder.
pub fn program_path(examples: &Path, task: &str) -> PathBuf {
    if LONG_HORIZON.contains(&task) {
        examples.join("long_horizon").join(format!("{task}.copa"))
    } else {
        examples.join(format!("{task}.copa"))
    }
}
