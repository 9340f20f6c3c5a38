//! `copac check`, `fmt`, `import`, `doc`: the language commands.
//!
//! Exit codes follow [`super::Failure`]: 0 clean (warnings allowed), 1 the
//! program has errors, 2 usage, 4 a file cannot be read or written.

use super::{read_text, write_atomic, CliError, CliResult, Failure};
use crate::check::{self, LoadOptions};
use crate::diag::{self, Diagnostic};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Programs to check: copa, a chatty answer with a ```copa fence, or a CoPa-format response.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print diagnostics as a JSON array (with file, line, column) on stdout.
    #[arg(long)]
    pub json: bool,
    /// For CoPa-format responses: the grasped part (`spoon.handle` or `#3`).
    #[arg(long)]
    pub grasp: Option<String>,
}

#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    pub file: PathBuf,
    /// Do not print; exit 1 if the file is not in canonical form.
    #[arg(long, conflicts_with = "write")]
    pub check: bool,
    /// Rewrite the file in place (atomically) instead of printing.
    #[arg(long)]
    pub write: bool,
}

#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// A CoPa-format response (`<Start Constraint>` ... blocks).
    pub file: PathBuf,
    /// The grasped part: `spoon.handle` or `#3`.
    #[arg(long)]
    pub grasp: Option<String>,
    /// Write the program here (atomically) instead of stdout.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct DocArgs {
    /// What to print: `language` (the whole reference), `stdlib`, or `prompt`
    /// (the constraint-generation system prompt).
    #[arg(default_value = "language")]
    pub topic: String,
}

/// The language reference, as shipped.
pub const LANGUAGE_MD: &str = include_str!("../../docs/language.md");
/// The constraint-generation system prompt.
pub const PROMPT_MD: &str = include_str!("../../prompts/constraint_generation.md");

fn render(name: &str, source: &str, diags: &[Diagnostic]) -> String {
    if std::io::stderr().is_terminal() {
        diag::render_color(name, source, diags)
    } else {
        diag::render_text(name, source, diags)
    }
}

pub fn run_check(args: CheckArgs) -> CliResult {
    let mut any_error = false;
    let mut json = Vec::new();
    let options = LoadOptions {
        grasp: args.grasp.clone(),
    };
    for path in &args.files {
        let name = path.display().to_string();
        let text = read_text(path)?;
        let loaded = check::load_with(&name, &text, None, &options);
        any_error |= diag::has_errors(&loaded.diagnostics);
        if args.json {
            if let serde_json::Value::Array(items) =
                diag::to_json(&name, &loaded.source, &loaded.diagnostics)
            {
                json.extend(items);
            }
            continue;
        }
        if !loaded.diagnostics.is_empty() {
            eprint!("{}", render(&name, &loaded.source, &loaded.diagnostics));
        }
        if let Some(p) = &loaded.program {
            let poses: usize = p.steps.iter().map(|s| s.poses.len()).sum();
            println!(
                "ok: {name}: {} grasp{}, {poses} pose{}, {} primitive constraint{}",
                p.steps.len(),
                plural(p.steps.len()),
                plural(poses),
                p.constraints.len(),
                plural(p.constraints.len())
            );
        }
    }
    if args.json {
        let text = serde_json::to_string_pretty(&serde_json::Value::Array(json))
            .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
        println!("{text}");
    }
    if any_error {
        Err(CliError::new(Failure::Diagnostics, ""))
    } else {
        Ok(())
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

pub fn run_fmt(args: FmtArgs) -> CliResult {
    let name = args.file.display().to_string();
    let text = read_text(&args.file)?;
    let (file, diags) = crate::syntax::parse(&text);
    if diag::has_errors(&diags) {
        return Err(CliError::new(
            Failure::Diagnostics,
            format!(
                "{}error: {name} has syntax errors; not formatted",
                render(&name, &text, &diags)
            ),
        ));
    }
    let formatted = file
        .map(|f| crate::syntax::fmt::format_file(&f))
        .unwrap_or_default();
    if args.check {
        if formatted != text {
            return Err(CliError::new(
                Failure::Diagnostics,
                format!("{name}: not in canonical form (run `copac fmt --write {name}`)"),
            ));
        }
        return Ok(());
    }
    if args.write {
        if formatted != text {
            write_atomic(&args.file, formatted.as_bytes())?;
        }
        return Ok(());
    }
    print!("{formatted}");
    Ok(())
}

pub fn run_import(args: ImportArgs) -> CliResult {
    let name = args.file.display().to_string();
    let text = read_text(&args.file)?;
    if !crate::syntax::import::is_copa_response(&text) {
        return Err(CliError::new(
            Failure::Diagnostics,
            format!("error: {name} has no `<Start Constraint>` or `<Start Subsequent Actions>` block; it is not a CoPa-format response"),
        ));
    }
    let loaded = check::load_with(&name, &text, None, &LoadOptions { grasp: args.grasp });
    if !loaded.diagnostics.is_empty() {
        eprint!("{}", render(&name, &loaded.source, &loaded.diagnostics));
    }
    if diag::has_errors(&loaded.diagnostics) {
        return Err(CliError::new(
            Failure::Diagnostics,
            format!("error: {name} was not imported"),
        ));
    }
    match args.output {
        Some(out) => write_atomic(&out, loaded.copa.as_bytes()),
        None => {
            print!("{}", loaded.copa);
            Ok(())
        }
    }
}

pub fn run_doc(args: DocArgs) -> CliResult {
    match args.topic.as_str() {
        "language" => print!("{LANGUAGE_MD}"),
        "stdlib" => print!("{}", check::stdlib_reference()),
        "prompt" => print!("{PROMPT_MD}"),
        other => {
            return Err(CliError::new(
                Failure::Usage,
                format!("error: unknown topic `{other}`; topics: language, stdlib, prompt"),
            ))
        }
    }
    Ok(())
}
