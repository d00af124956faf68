//! `bpm design` and `bpm merge`: specs to output folders, shards and their merge.

use super::*;
use crate::sweep::Shard;

/// `bpm design` arguments.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// Spec files (TOML). Without any, the built-in arm-prosthesis example runs.
    #[arg(value_name = "SPEC")]
    pub specs: Vec<PathBuf>,
    /// Output folder (default ./bpm-out/<spec name>; with several specs, one folder per spec inside).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Evaluate only slice K of N of the grid (e.g. 2/8), for a job array; combine with `bpm merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// A muscle TOML to build the candidates from, instead of the spec's `design.muscle`.
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
}

/// `bpm merge` arguments.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the shards.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The built-in example spec (thesis chapter 1 arm prosthesis).
pub const BUILTIN_SPEC: (&str, &str) = (
    "built-in specs/arm-prosthesis.toml",
    include_str!("../../specs/arm-prosthesis.toml"),
);

fn parse_shard(s: &str) -> Result<Shard, CliError> {
    let bad = || {
        input(anyhow::anyhow!(
            "--shard: \"{s}\" is not K/N with 1 ≤ K ≤ N, e.g. --shard 2/8"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if index == 0 || count == 0 || index > count {
        return Err(bad());
    }
    Ok(Shard { index, count })
}

/// A folder name from a spec name: lower case, letters, digits and dashes.
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    let out = out.trim_end_matches('-').to_string();
    if out.is_empty() { "design".into() } else { out }
}

fn progress_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::hidden(),
    );
    if !quiet && std::io::stderr().is_terminal() {
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent}% of {human_len} candidates, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    }
    bar
}

/// Where a design run writes.
enum OutDir {
    /// Exactly this folder.
    Exact(PathBuf),
    /// A folder named after the spec inside this one.
    PerSpec(PathBuf),
}

impl OutDir {
    /// `--out` as given for one spec, or `./bpm-out/<spec name>`.
    fn single(out: &Option<PathBuf>) -> OutDir {
        out.clone()
            .map_or_else(|| OutDir::PerSpec("bpm-out".into()), OutDir::Exact)
    }
}

fn design_one(
    text: &str,
    file: &str,
    base: &std::path::Path,
    out: &OutDir,
    shard: Shard,
    quiet: bool,
    muscle: Option<&std::path::Path>,
) -> Result<PathBuf, CliError> {
    let mut spec = crate::spec::parse(file, text, base).map_err(input)?;
    if let Some(path) = muscle {
        let m = crate::muscle_file::load(path).map_err(input)?;
        spec.family = crate::spec::MuscleFamily::from_muscle(path.display().to_string(), m);
    }
    let out = match out {
        OutDir::Exact(dir) => dir.clone(),
        OutDir::PerSpec(root) => root.join(slug(&spec.name)),
    };
    let total = spec.grid.candidates() / shard.count;
    let bar = progress_bar(total, quiet);
    let t0 = std::time::Instant::now();
    let visible = std::sync::atomic::AtomicBool::new(false);
    let tick = |n: u64| {
        bar.inc(n);
        // Only runs longer than about a second get a bar.
        if !quiet
            && t0.elapsed().as_secs_f64() > 1.0
            && !visible.swap(true, std::sync::atomic::Ordering::Relaxed)
        {
            use std::io::IsTerminal;
            if std::io::stderr().is_terminal() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
    };
    bar.set_message(spec.name.clone());
    let files = crate::design::run(&spec, file, base, shard, &tick);
    bar.finish_and_clear();
    let files = files.map_err(|e| CliError::Internal(e.into()))?;
    crate::design::write_all(&out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", out.display())))
    })?;
    Ok(out)
}

pub(super) fn design(args: DesignArgs) -> Result<(), CliError> {
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or(Shard::ALL);
    let cwd = PathBuf::from(".");
    if args.specs.is_empty() {
        let dir = design_one(
            BUILTIN_SPEC.1,
            BUILTIN_SPEC.0,
            &cwd,
            &OutDir::single(&args.out),
            shard,
            args.quiet,
            args.muscle.as_deref(),
        )?;
        eprintln!("wrote {}", dir.display());
        return Ok(());
    }
    let several = args.specs.len() > 1;
    let mut failed = 0;
    for path in &args.specs {
        let file = path.display().to_string();
        let result = std::fs::read_to_string(path)
            .map_err(|e| input(anyhow::anyhow!("{file}: cannot read the spec: {e}")))
            .and_then(|text| {
                let base = path.parent().map_or(cwd.clone(), |p| {
                    if p.as_os_str().is_empty() {
                        cwd.clone()
                    } else {
                        p.to_path_buf()
                    }
                });
                let out = if several {
                    OutDir::PerSpec(args.out.clone().unwrap_or_else(|| "bpm-out".into()))
                } else {
                    OutDir::single(&args.out)
                };
                design_one(
                    &text,
                    &file,
                    &base,
                    &out,
                    shard,
                    args.quiet,
                    args.muscle.as_deref(),
                )
            });
        match result {
            Ok(dir) => eprintln!("wrote {}", dir.display()),
            Err(e) if several => {
                failed += 1;
                eprintln!("error: {}", e.error());
                if e.exit_code() == 1 {
                    return Err(e);
                }
            }
            Err(e) => return Err(e),
        }
    }
    if failed > 0 {
        return Err(input(anyhow::anyhow!(
            "{failed} of {} specs failed; the others were written",
            args.specs.len()
        )));
    }
    Ok(())
}

pub(super) fn merge(args: MergeArgs) -> Result<(), CliError> {
    let files = crate::design::merge(&args.dirs).map_err(input)?;
    crate::design::write_all(&args.out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", args.out.display())))
    })?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
