#[test]
fn timing() {
    let src = std::fs::read_to_string("benches/frontend.rs").unwrap();
    let _ = src;
    let long = include_str!("check/ok/user_definitions.copa");
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(copac::syntax::parse(std::hint::black_box(long)));
    }
    let p = t.elapsed().as_secs_f64() / n as f64 * 1e6;
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(copac::check::check(std::hint::black_box(long), None));
    }
    let c = t.elapsed().as_secs_f64() / n as f64 * 1e6;
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(copac::syntax::layout::pieces(std::hint::black_box(long)));
    }
    let l = t.elapsed().as_secs_f64() / n as f64 * 1e6;
    use pest::Parser;
    let line = "require directly_above(spoon.handle.head, cup.rim.center, 5 cm)";
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(
            copac::syntax::CopaParser::parse(
                copac::syntax::Rule::constraint_stmt,
                std::hint::black_box(line),
            )
            .is_ok(),
        );
    }
    let one = t.elapsed().as_secs_f64() / n as f64 * 1e6;
    eprintln!(
        "parse {p:.1} us, parse+check {c:.1} us, layout {l:.2} us, one pest stmt {one:.2} us"
    );
}
