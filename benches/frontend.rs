//! Front-end speed: parse (pest alone, the one parser) of every example and
//! of the 42-line program calling every stdlib constraint; parse + check of
//! every example, of a 30-line program, and of a CoPa-format response
//! (import + check).
//!
//! `parse/pest_floor_every_stdlib_constraint` runs pest alone with the
//! cheapest grammar there is over the same 42-line text (benches/floor/
//! tokens.pest: a flat token stream, no structure): the floor under which
//! no pest grammar of copa can parse it.
//!
//! Run: `cargo bench --bench frontend`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

const EXAMPLES: &[(&str, &str)] = &[
    ("hammer_nail", include_str!("../examples/hammer_nail.copa")),
    (
        "find_scissors",
        include_str!("../examples/find_scissors.copa"),
    ),
    (
        "press_button",
        include_str!("../examples/press_button.copa"),
    ),
    ("open_drawer", include_str!("../examples/open_drawer.copa")),
    ("pour_water", include_str!("../examples/pour_water.copa")),
    (
        "eraser_drawer",
        include_str!("../examples/eraser_drawer.copa"),
    ),
    ("flower_vase", include_str!("../examples/flower_vase.copa")),
    (
        "glasses_shelf",
        include_str!("../examples/glasses_shelf.copa"),
    ),
    ("spoon_cup", include_str!("../examples/spoon_cup.copa")),
    ("sweep_nuts", include_str!("../examples/sweep_nuts.copa")),
];

/// A 30-line, two-grasp program using stdlib calls, user definitions,
/// arithmetic and every action kind.
fn thirty_lines() -> String {
    let mut s = String::from(
        "copa 1\ntask \"Make pour-over coffee\"\n\n/// Hover over a target.\nconstraint hover(p: point, d: direction, target: point, h: length = 5 cm) {\n  require directly_above(p, target, h)\n  require within_angle(d, world.down, 3 deg)\n}\n\ngrasp filter.rim\npose over_cup {\n",
    );
    for i in 0..4 {
        s.push_str(&format!(
            "  prefer distance(filter.rim.center, cup.rim.center + [0, 0, {}] cm) <= {} cm weight 0.5\n",
            i,
            i + 3
        ));
    }
    s.push_str("  require parallel(filter.rim.normal, cup.rim.normal)\n  require hover(filter.rim.center, -filter.rim.normal, cup.rim.center, 3 cm)\n}\nthen move down 3 cm\nthen open gripper\n\ngrasp kettle.handle\npose over_filter {\n  require directly_above(kettle.spout.head, filter.rim.center, 8 cm)\n  require angle(kettle.spout.dir, world.down) >= 60 deg\n  require 10 cm <= height_above_table(kettle.handle.center) <= 40 cm\n  prefer perpendicular(gripper.closing, world.z)\n}\nthen rotate 90 deg\nthen move 2 cm along -world.x\n");
    s
}

/// The 42-line program that calls every stdlib constraint once.
const EVERY_STDLIB: &str = include_str!("../tests/ir/every_stdlib_constraint/program.copa");

/// Flat tokens over copa text: pest's floor (see the module doc).
#[derive(pest_derive::Parser)]
#[grammar = "../benches/floor/tokens.pest"]
struct FlatTokens;

/// The number of flat tokens pest finds in `src`.
fn flat_tokens(src: &str) -> usize {
    use pest::Parser;
    FlatTokens::parse(Rule::tokens, src).map_or(0, |pairs| pairs.flatten().count())
}

const RESPONSE: &str = include_str!("../tests/import/sloppy_numbering_units.txt");

fn frontend(c: &mut Criterion) {
    let mut group = c.benchmark_group("parse");
    for (name, src) in EXAMPLES {
        group.bench_function(*name, |b| b.iter(|| copac::syntax::parse(black_box(src))));
    }
    group.bench_function("every_stdlib_constraint", |b| {
        b.iter(|| copac::syntax::parse(black_box(EVERY_STDLIB)))
    });
    assert!(
        flat_tokens(EVERY_STDLIB) > 600,
        "the floor grammar must read the whole program"
    );
    group.bench_function("pest_floor_every_stdlib_constraint", |b| {
        b.iter(|| flat_tokens(black_box(EVERY_STDLIB)))
    });
    group.finish();

    let mut group = c.benchmark_group("parse+check");
    for (name, src) in EXAMPLES {
        group.bench_function(*name, |b| {
            b.iter(|| copac::check::check(black_box(src), None))
        });
    }
    let long = thirty_lines();
    assert_eq!(
        long.lines().count(),
        30,
        "the long program must be 30 lines"
    );
    assert!(
        copac::check::check(&long, None).program.is_some(),
        "the long program must check"
    );
    group.bench_function("thirty_lines", |b| {
        b.iter(|| copac::check::check(black_box(&long), None))
    });
    group.bench_function("copa_response_import", |b| {
        b.iter(|| copac::check::load("r.txt", black_box(RESPONSE), None))
    });
    group.finish();
}

criterion_group!(benches, frontend);
criterion_main!(benches);
