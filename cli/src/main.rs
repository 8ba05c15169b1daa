//! The `meshmorph` command: argument parsing and orchestration only. The work is
//! done by the library crates; this file wires them and maps outcomes to exit
//! codes that scripts can trust: 0 success, 1 the job ran but found problems,
//! 2 bad input or usage.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `println!` that treats a closed standard output (`meshmorph info x | head`) as
/// the end of the job, not a panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            return Err(e.into());
        }
    }};
}

/// `eprintln!` for what a run says of itself (progress lines, counts, notes), which
/// `--quiet` silences; errors and warnings are always said.
macro_rules! say {
    ($($arg:tt)*) => {{
        if !crate::quiet() {
            eprintln!($($arg)*);
        }
    }};
}

mod batch;
mod morph;
mod quality;
mod render;
mod study;
mod verify;
mod walk;

use clap::{Parser, Subcommand};
use meshmorph_core::{Mesh, WriteOptions};
use meshmorph_io::Registry;
use serde::Serialize;

#[derive(Parser)]
#[command(
    name = "meshmorph",
    version,
    about = "Convert, audit and morph computational meshes",
    after_help = "Examples (from the repository's root; every one runs in a test):\n  meshmorph convert fixtures/plate_spcd.bdf plate.vtu\n  meshmorph convert fixtures/bracket.bdf bracket-large.bdf -O field=large\n  meshmorph info fixtures/plate_spcd.bdf --json\n  cat examples/rotating_block/block2d.vtk | meshmorph convert - block.vtu --from vtk\n\nExit codes: 0 success, 1 the job ran but found problems, 2 bad input or usage."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Take what a reader lets pass with a warning (a deck without ENDDATA) as an
    /// error.
    #[arg(long, global = true)]
    strict: bool,
    /// Say nothing but errors and warnings on stderr (no counts, notes or progress).
    #[arg(long, short = 'q', global = true)]
    quiet: bool,
}

static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// A rank other than 0 of a run over several MPI processes: it says nothing that
/// rank 0 says for the run.
static SECONDARY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

pub(crate) fn secondary_rank() -> bool {
    SECONDARY.load(std::sync::atomic::Ordering::Relaxed)
}

pub(crate) fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

/// A progress bar for `len` steps, hidden with `--quiet` (and, as indicatif does,
/// when stderr is not a terminal).
pub(crate) fn progress_bar(len: u64) -> indicatif::ProgressBar {
    if quiet() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(len)
    }
}

/// `--strict`, for every run of the process.
static STRICT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A run's file ledger (see meshmorph_io::Outputs), strict when `--strict` is given.
pub(crate) fn new_run() -> meshmorph_io::Outputs {
    let mut run = meshmorph_io::Outputs::new();
    run.set_strict(STRICT.load(std::sync::atomic::Ordering::Relaxed));
    run
}

/// The warnings of the run's reads so far, on stderr.
pub(crate) fn print_warnings(run: &mut meshmorph_io::Outputs) {
    for w in run.take_warnings() {
        eprintln!("warning: {w}");
    }
    for n in run.take_notes() {
        say!("note: {n}");
    }
}

#[derive(Subcommand)]
enum Command {
    /// Convert a mesh from one format to another (formats from the extensions).
    #[command(
        after_help = "Examples:\n  meshmorph convert fixtures/plate_spcd.bdf plate.vtu\n  meshmorph convert --batch examples/ --recursive --to vtu --out-dir vtu/\n  SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=4 meshmorph convert --batch examples/ --recursive --to vtu --out-dir vtu/ --shard auto\n  meshmorph convert fixtures/bracket.bdf bracket-large.bdf -O field=large\n  meshmorph convert examples/rotating_block/block2d.vtk block.vtk -O format=ascii -O version=4.2\n  meshmorph convert examples/hole2d/plate_with_hole.msh plate.stl && meshmorph convert plate.stl plate.vtu -I tolerance=1e-6\n  meshmorph convert examples/hole3d/block_with_cavity.msh block.cas -O format=binary\n  meshmorph convert - bracket.vtu --from nastran < fixtures/bracket.bdf\n  meshmorph convert examples/hole3d/block_with_cavity.msh block.pvtu --pieces 4 && meshmorph convert block.pvtu block.vtu"
    )]
    Convert {
        /// INPUT OUTPUT (- for standard input or output); with --batch, every path is an
        /// input: files, folders or glob patterns.
        #[arg(required = true, value_name = "PATH")]
        paths: Vec<PathBuf>,
        /// Input format (overrides the extension): see `meshmorph formats`.
        #[arg(long)]
        from: Option<String>,
        /// Output format (overrides the extension; required with --batch).
        #[arg(long)]
        to: Option<String>,
        /// Write option KEY=VALUE, repeatable (e.g. field=large, encoding=raw).
        #[arg(short = 'O', long = "option", value_name = "KEY=VALUE")]
        options: Vec<String>,
        /// Read option KEY=VALUE, repeatable (e.g. triangulate=yes for OBJ,
        /// tolerance=1e-6 for STL).
        #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
        read_options: Vec<String>,
        /// Cut the output into N pieces along a Hilbert curve, about equal in points
        /// (formats with pieces: .pvtu, .pvtp); the same as -O pieces=N.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        pieces: Option<u32>,
        /// Convert every mesh in the given files, folders and globs, in parallel.
        #[arg(long)]
        batch: bool,
        /// Where batch outputs go (the inputs' folder structure is kept).
        #[arg(long, value_name = "DIR", requires = "batch")]
        out_dir: Option<PathBuf>,
        /// Look into subfolders of folder inputs.
        #[arg(long, requires = "batch")]
        recursive: bool,
        /// Enter symlinked folders (each folder once).
        #[arg(long, requires = "batch")]
        follow: bool,
        /// Conversions at once (default: one per core).
        #[arg(long, value_name = "N", requires = "batch")]
        jobs: Option<usize>,
        /// Convert only shard I of N of the inputs (I from 1), the shards balanced
        /// by file size, or `auto` in a Slurm array job (from SLURM_ARRAY_TASK_ID
        /// and SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "I/N|auto", requires = "batch", value_parser = parse_shard)]
        shard: Option<meshmorph_api::shard::Shard>,
        /// Replace batch outputs that exist (a single conversion always replaces).
        #[arg(long, requires = "batch")]
        force: bool,
        /// Print a JSON summary of the batch.
        #[arg(long, requires = "batch")]
        json: bool,
        /// Verify each output once written, against REFERENCE (auto, pyvista, vtk,
        /// paraview or meshio; see `meshmorph verify`): a difference is a failure.
        #[arg(long, value_name = "REFERENCE", num_args = 0..=1, default_missing_value = "auto",
              value_parser = clap::builder::PossibleValuesParser::new(crate::verify::reference_names()))]
        verify: Option<String>,
    },
    /// Describe a mesh: points, dimension, cells by type, bounds, sets.
    #[command(
        after_help = "Examples:\n  meshmorph info fixtures/bracket.bdf\n  meshmorph info examples/hole3d/block_with_cavity.msh --json | jq .cells"
    )]
    Info {
        /// The mesh (- for standard input, with --from).
        input: PathBuf,
        /// Input format (overrides the extension): see `meshmorph formats`.
        #[arg(long)]
        from: Option<String>,
        /// Read option KEY=VALUE, repeatable (see `meshmorph formats`).
        #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
        read_options: Vec<String>,
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Check files against an independent reader (pyvista, which is VTK's readers,
    /// or meshio) run in Python: points, cells, arrays and volume signs agree.
    #[command(after_help = "Examples:
  meshmorph convert fixtures/bracket.bdf bracket.vtu && meshmorph verify bracket.vtu
  meshmorph verify examples/hole3d/block_with_cavity.msh --reference meshio --json -

Exit 0 when every file agrees, 1 when one differs, 2 when one cannot be read.")]
    Verify {
        /// The files to check.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// The independent reader: auto (for VTK, STL and OBJ files the first of pyvista,
        /// vtk and paraview installed, else meshio; meshio for the others), pyvista,
        /// vtk (VTK's readers without pyvista), paraview (in pvpython) or meshio.
        #[arg(long, default_value = "auto", value_parser = clap::builder::PossibleValuesParser::new(crate::verify::reference_names()))]
        reference: String,
        /// The Python to run the reader in (default: MESHMORPH_PYTHON, else python3 on PATH).
        #[arg(long)]
        python: Option<PathBuf>,
        /// Also compare each file with the input it was made from: the same ids and
        /// cells, the largest point move, the quality before and after.
        #[arg(long, value_name = "ORIGINAL")]
        against: Option<PathBuf>,
        /// Write a JSON report to FILE (- for standard output).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Files checked at once (default: one per core).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Check only shard I of N of the files (I from 1), balanced by file size,
        /// or `auto` in a Slurm array job.
        #[arg(long, value_name = "I/N|auto", value_parser = parse_shard)]
        shard: Option<meshmorph_api::shard::Shard>,
    },
    /// Deform a mesh: the boundary moves as a motion spec (or a deck's SPC/SPCD)
    /// says, the interior follows (RBF, IDW, Delaunay graph, RBF-MSA, quaternions,
    /// elasticity, Laplacian, springs, TFI).
    #[command(
        after_help = "Examples:\n  meshmorph morph fixtures/plate_spcd.bdf -o plate-morphed.bdf   # SPC nodes move by SPCD\n  meshmorph morph examples/cylinder_slide/cylinder_with_hole.msh -o cylinder.vtu --motion examples/cylinder_slide/motion.toml --kernel wendland-c2 --radius 1.5 --poly none\n  meshmorph morph examples/hole3d/block_with_cavity.msh -o block.vtu --motion examples/hole3d/motion.toml --steps 4 --report report.json --html report.html\n  meshmorph morph examples/hole3d/block_with_cavity.msh -o block-greedy.vtu --motion examples/hole3d/motion.toml --greedy 1e-3\n  meshmorph morph examples/hole2d/plate_with_hole.msh -o plate.vtu --motion examples/hole2d/motion.toml --method idw --weights shepard --power 3\n  meshmorph morph examples/rotating_block/block2d.vtk -o turned.vtu --motion examples/rotating_block/motion.toml --method rbf-msa --background-cells 12\n  meshmorph morph examples/bent_wing/wing.vtk -o wing.vtu --motion examples/bent_wing/motion.toml --method quaternion\n  meshmorph morph examples/hole2d/plate_with_hole.msh -o groups.vtu --motion examples/hole2d/motion.toml --dry-run\n\nMotion specs (selectors, motions, slides, examples): docs/motion-spec.md\n\nOver MPI ranks (a build with the mpi feature; docs/cluster.md): mpirun -n 4 meshmorph morph IN -o OUT.pvtu --motion SPEC ...\nevery rank holds only its part of the mesh (its pieces of a .pvtu, else the part it cuts from the whole), fits the field,\nmoves its points and writes its piece. rbf (and --greedy), rbf-msa, idw and delaunay-graph share the work;\nthe FEM methods (elastic, laplacian, springs, ...) run in one process."
    )]
    Morph(Box<morph::MorphArgs>),
    /// Compare morphing methods: each at increasing fractions of one motion, with
    /// minimum and mean scaled Jacobian, inverted cells and time (table, JSON, HTML
    /// with plots).
    #[command(
        after_help = "Examples:\n  meshmorph study examples/rotating_block/block2d.vtk --motion examples/rotating_block/motion.toml --methods rbf,rbf-msa,quaternion --scale 0:1:3 --html study.html\n  meshmorph study examples/hole2d/plate_with_hole.msh --motion examples/hole2d/motion.toml --methods idw,delaunay-graph --scale 0:2:4 --steps 4 --json -\n\nExit codes: 0 every morph valid; 1 a morph failed or inverted a cell; 2 bad input."
    )]
    Study(Box<study::StudyArgs>),
    /// Write a mesh with one cell array per quality measure (VTK's names), for
    /// ParaView or pyvista.
    #[command(
        after_help = "Examples:\n  meshmorph quality examples/hole3d/block_with_cavity.msh -o block-quality.vtu\n  meshmorph quality fixtures/bracket.bdf -o bracket.vtu --metrics scaled_jacobian,aspect_ratio,skew\n  meshmorph quality examples/hole2d/plate_with_hole.msh -o plate.vtu --metrics all\n\nMeasures: see `meshmorph measures`. Cells a measure is not defined for get NaN."
    )]
    Quality(Box<quality::QualityArgs>),
    /// Check meshes before a run: statistics per measure, inverted cells, worst
    /// cells, thresholds; text, JSON, CSV and HTML reports.
    #[command(
        after_help = "Examples:\n  meshmorph audit examples/ --recursive --html report.html\n  meshmorph audit examples/hole3d/block_with_cavity.msh fixtures/bracket.bdf --html report.html --pictures\n  meshmorph audit examples/*/*.msh --fail-if 'scaled_jacobian<0.2' --fail-if 'non_orthogonality>70'\n  meshmorph audit fixtures/bracket.bdf --json - | jq '.files[0].metrics.scaled_jacobian.p50'\n  meshmorph audit examples/ --recursive --metrics all --csv quality.csv\n  meshmorph audit examples/*/*.msh --shard 1/2 --json part-1.json && meshmorph audit examples/*/*.msh --shard 2/2 --json part-2.json && meshmorph audit --merge part-*.json --html report.html\n\nExit codes: 0 every file readable, without inverted cells and within every --fail-if;\n1 a file failed a check; 2 a file could not be read."
    )]
    Audit(Box<quality::AuditArgs>),
    /// Draw a mesh as PNG or SVG: 2D cells as they are, 3D cells as their boundary
    /// (optionally clipped), coloured by a field or a quality measure with a colour
    /// bar; inverted cells outlined in red.
    #[command(
        after_help = "Examples:\n  meshmorph render examples/hole2d/plate_with_hole.msh -o plate.png --color quality:scaled_jacobian --edges\n  meshmorph morph examples/hole3d/block_with_cavity.msh -o block.vtu --motion examples/hole3d/motion.toml && meshmorph render block.vtu -o block.svg --color displacement --clip z=0.5 --view z\n  meshmorph render fixtures/bracket.bdf -o bracket.png --view 30,20 --size 1200x900 --title Bracket --edges\n  meshmorph render examples/bent_wing/wing.vtk -o - --format svg --color quality:skew --cmap turbo > wing.svg"
    )]
    Render(Box<render::RenderArgs>),
    /// List the quality measures: VTK's per cell shape, and the CFD checks.
    Measures {
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// List the formats meshmorph reads and writes.
    Formats {
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Print a shell completion script.
    #[command(
        after_help = "Examples:\n  meshmorph completions bash > meshmorph.bash && . ./meshmorph.bash\n  meshmorph completions bash > ~/.local/share/bash-completion/completions/meshmorph\n  meshmorph completions zsh > ~/.zfunc/_meshmorph\n  meshmorph completions fish > ~/.config/fish/completions/meshmorph.fish"
    )]
    Completions {
        /// bash, zsh, fish, powershell or elvish.
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), for `man`.
    #[command(after_help = "Examples:\n  meshmorph man > meshmorph.1 && man ./meshmorph.1")]
    Man,
    /// Read one file and write it to standard output for a parent meshmorph: the
    /// child process crash-prone readers (CGNS's libhdf5) run in.
    #[command(name = "__read-isolated", hide = true)]
    ReadIsolated {
        /// The format to read the file as.
        #[arg(long)]
        format: String,
        /// Read option KEY=VALUE, repeatable.
        #[arg(short = 'I', value_name = "KEY=VALUE")]
        read_options: Vec<String>,
        /// The parent's scratch file to write the mesh to (else standard output).
        #[arg(long)]
        to: Option<PathBuf>,
        /// The file.
        path: PathBuf,
    },
}

/// When `main` began: a report's `since_start` counts from here, so that what no
/// phase covers (argument parsing, set-up, the report itself) shows too.
pub static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();

fn main() -> ExitCode {
    STARTED.get_or_init(std::time::Instant::now);
    let matches = <Cli as clap::CommandFactory>::command().get_matches();
    let cli = match <Cli as clap::FromArgMatches>::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    // Method options given on the command line that the chosen methods do not use.
    for (sub, methods) in [("morph", "method"), ("study", "methods")] {
        if let Some(m) = matches.subcommand_matches(sub) {
            let chosen: Vec<String> = m
                .get_many::<String>(methods)
                .map(|v| v.cloned().collect())
                .unwrap_or_default();
            for id in m.ids() {
                let given =
                    m.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine);
                if given && !morph::option_applies(id.as_str(), &chosen) {
                    eprintln!(
                        "warning: --{} does not apply to --{methods} {}: ignored",
                        id.as_str().replace('_', "-"),
                        chosen.join(",")
                    );
                }
            }
        }
    }
    STRICT.store(cli.strict, std::sync::atomic::Ordering::Relaxed);
    QUIET.store(cli.quiet, std::sync::atomic::Ordering::Relaxed);
    if let Err(e) = meshmorph_io::remove_temporaries_on_signals() {
        eprintln!("meshmorph: warning: temporaries will not be removed on signals: {e}");
    }
    if let Command::ReadIsolated {
        format,
        read_options,
        to,
        path,
    } = &cli.command
    {
        let options = match parse_options(read_options) {
            Ok(o) => o,
            Err(_) => return ExitCode::from(2),
        };
        let mut out = std::io::stdout().lock();
        let code = meshmorph_io::isolated::serve(
            &Registry::default(),
            format,
            path,
            &options,
            to.as_deref(),
            &mut out,
        );
        return ExitCode::from(code as u8);
    }
    // Under mpirun: MPI, and only the morph shares work among the ranks.
    let cluster = match meshmorph_cluster::Cluster::init() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("meshmorph: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(c) = &cluster {
        if !matches!(cli.command, Command::Morph(_)) {
            if c.rank() == 0 {
                eprintln!(
                    "meshmorph: only morph runs over several MPI ranks (this run has {})",
                    c.size()
                );
            }
            return ExitCode::from(2);
        }
        // One rank speaks for the run.
        if c.rank() > 0 {
            QUIET.store(true, std::sync::atomic::Ordering::Relaxed);
            SECONDARY.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
    // Readers a corrupt file can crash (CGNS's libhdf5) read in a child: this
    // binary again, its hidden __read-isolated command.
    let registry = match std::env::current_exe() {
        Ok(exe) => Registry::default().isolating(meshmorph_io::isolated::Isolation::new(
            exe,
            ["__read-isolated"],
        )),
        Err(_) => Registry::default(),
    };
    let result = match cli.command {
        Command::Convert {
            paths,
            from,
            to,
            mut options,
            read_options,
            pieces,
            batch,
            out_dir,
            recursive,
            follow,
            jobs,
            shard,
            force,
            json,
            verify,
        } => {
            if let Some(n) = pieces {
                options.push(format!("pieces={n}"));
            }
            if batch {
                batch::run(
                    &registry,
                    &batch::Job {
                        inputs: paths,
                        from,
                        to,
                        options,
                        read_options,
                        out_dir,
                        recursive,
                        follow,
                        jobs,
                        shard,
                        force,
                        json,
                        verify,
                    },
                )
            } else if paths.len() != 2 {
                Err(anyhow::anyhow!(
                    "convert takes INPUT and OUTPUT (or --batch PATHS... --to FMT --out-dir DIR)"
                ))
            } else {
                convert(
                    &registry,
                    &paths[0],
                    &paths[1],
                    from.as_deref(),
                    to.as_deref(),
                    &options,
                    &read_options,
                )
                .map(|code| match verify.as_deref() {
                    Some(r) if code == ExitCode::SUCCESS && paths[1] != Path::new("-") => {
                        match verify::written(&registry, &paths[1], r) {
                            Ok(()) => code,
                            Err(e) => {
                                eprintln!("meshmorph: {e}");
                                ExitCode::from(1)
                            }
                        }
                    }
                    _ => code,
                })
            }
        }
        Command::Info {
            input,
            from,
            read_options,
            json,
        } => info(&registry, &input, from.as_deref(), &read_options, json),
        Command::Formats { json } => formats(&registry, json),
        Command::Verify {
            paths,
            reference,
            python,
            against,
            json,
            jobs,
            shard,
        } => verify::run(
            &registry,
            &take_shard(paths, |p| p.as_path(), shard).0,
            &verify::Options {
                reference: &reference,
                python: python.as_deref(),
                against: against.as_deref(),
                json: json.as_deref(),
                jobs,
            },
        ),
        Command::Morph(args) => morph::run(&registry, &args, cluster.as_ref()),
        Command::Study(args) => study::run(&registry, &args),
        Command::Render(args) => render::run(&registry, &args),
        Command::Quality(args) => quality::quality(&registry, &args),
        Command::Audit(args) => quality::audit(&registry, &args),
        Command::Measures { json } => quality::list_measures(json),
        Command::Completions { shell } => {
            let mut command = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut command, "meshmorph", &mut std::io::stdout());
            Ok(ExitCode::SUCCESS)
        }
        Command::Man => man(),
        Command::ReadIsolated { .. } => Ok(ExitCode::from(2)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("meshmorph: {}", error_text(&e));
            ExitCode::from(2)
        }
    }
}

/// The manual page: clap_mangen's roff for the command, then each subcommand's.
fn man() -> anyhow::Result<ExitCode> {
    let command = <Cli as clap::CommandFactory>::command();
    let mut page = Vec::new();
    clap_mangen::Man::new(command.clone()).render(&mut page)?;
    // Each subcommand as a page of its own after the main one (meshmorph-morph...).
    for sub in command.get_subcommands() {
        // clap's names are 'static without its `string` feature; the few bytes leaked
        // live as long as this one-shot command does.
        let name: &'static str = format!("meshmorph-{}", sub.get_name()).leak();
        clap_mangen::Man::new(sub.clone().name(name)).render(&mut page)?;
    }
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(&page).and_then(|_| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(e.into());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// An error and its causes on one line, each said once: library errors often show
/// their source in their own message already (`path: No such file`), and anyhow's
/// `{:#}` would repeat it.
pub(crate) fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    // The libraries' messages name no flag; the command's hint does.
    for cause in e.chain() {
        match cause.downcast_ref::<meshmorph_io::IoError>() {
            Some(meshmorph_io::IoError::Undetected { .. }) => {
                text.push_str(" with --from/--to (see `meshmorph formats`)");
                break;
            }
            Some(meshmorph_io::IoError::UnknownFormat(_)) => {
                text.push_str(" (see `meshmorph formats`)");
                break;
            }
            _ => {}
        }
    }
    text
}

/// Say so when a volume mesh goes to a surface format (its boundary is written).
pub(crate) fn note_surface(registry: &Registry, mesh: &Mesh, output: &Path, to: Option<&str>) {
    let surface = registry
        .detect_write(output, to)
        .is_ok_and(|f| f.info().surface_only);
    if surface && mesh.cells().iter().any(|b| b.cell_type().dimension() == 3) {
        say!(
            "meshmorph: {} holds surfaces: writing the boundary surface of the volume mesh",
            output.display()
        );
    }
}

/// What `--shard` takes: `I/N` (from 1) or `auto` (a Slurm array task's).
pub(crate) fn parse_shard(text: &str) -> Result<meshmorph_api::shard::Shard, String> {
    text.parse()
        .map_err(|e: meshmorph_api::shard::ShardError| e.to_string())
}

/// The items of `shard` among `items` (every item without a shard), balanced by
/// the bytes at each item's path, and their positions in `items`.
pub(crate) fn take_shard<T>(
    items: Vec<T>,
    path: impl Fn(&T) -> &Path,
    shard: Option<meshmorph_api::shard::Shard>,
) -> (Vec<T>, Vec<usize>) {
    let Some(shard) = shard else {
        let all = (0..items.len()).collect();
        return (items, all);
    };
    let sizes: Vec<u64> = items
        .iter()
        .map(|i| meshmorph_api::shard::input_bytes(path(i)))
        .collect();
    let mine = shard.select(&sizes);
    let mut keep = vec![false; items.len()];
    for &i in &mine {
        keep[i] = true;
    }
    let taken = items
        .into_iter()
        .zip(keep)
        .filter_map(|(item, k)| k.then_some(item))
        .collect();
    say!(
        "meshmorph: shard {shard}: {} of the {} inputs",
        mine.len(),
        sizes.len()
    );
    (taken, mine)
}

pub(crate) fn parse_options(options: &[String]) -> anyhow::Result<WriteOptions> {
    let mut out = WriteOptions::new();
    for o in options {
        let (k, v) = o
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("option {o:?} is not KEY=VALUE"))?;
        out.set(k.trim(), v.trim());
    }
    Ok(out)
}

fn convert(
    registry: &Registry,
    input: &Path,
    output: &Path,
    from: Option<&str>,
    to: Option<&str>,
    options: &[String],
    read_options: &[String],
) -> anyhow::Result<ExitCode> {
    let options = parse_options(options)?;
    let read_options = parse_options(read_options)?;
    let mut run = new_run();
    run.input(input)?;
    let out = run.output(output)?;
    let converted =
        registry.convert_into_run(&mut run, input, from, &read_options, out, to, &options)?;
    let mesh = converted.mesh;
    print_warnings(&mut run);
    note_surface(registry, &mesh, output, to);
    run.commit()?;
    note_left_out(input, output, &converted.left_out);
    if output != Path::new("-") {
        say!(
            "{} -> {}: {} points, {} cells",
            input.display(),
            output.display(),
            mesh.points().len(),
            mesh.cell_count()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Say what a conversion left out of its output (a deck's cards a mesh does not
/// hold), so that nothing is dropped without a word.
pub(crate) fn note_left_out(input: &Path, output: &Path, left_out: &[String]) {
    if !left_out.is_empty() {
        say!(
            "note: {}: not in {} (records a mesh does not hold): {}",
            input.display(),
            output.display(),
            left_out.join(", ")
        );
    }
}

#[derive(Serialize)]
struct Info {
    path: String,
    format: String,
    points: usize,
    dimension: u8,
    cells: BTreeMap<String, usize>,
    bounds: Option<[[f64; 3]; 2]>,
    sets: Sets,
    point_data: Vec<String>,
    cell_data: Vec<String>,
    unsupported_cards: BTreeMap<String, usize>,
    /// A structured grid's point lattice [ni, nj, nk].
    #[serde(skip_serializing_if = "Option::is_none")]
    structure: Option<[usize; 3]>,
}

#[derive(Serialize)]
struct Sets {
    point: BTreeMap<String, usize>,
    cell: BTreeMap<String, usize>,
}

fn info(
    registry: &Registry,
    input: &Path,
    from: Option<&str>,
    read_options: &[String],
    json: bool,
) -> anyhow::Result<ExitCode> {
    let read_options = parse_options(read_options)?;
    let head = if input == Path::new("-") {
        Vec::new()
    } else {
        meshmorph_io::read_head(input)?
    };
    let format = registry.detect_read(input, &head, from)?.info().name;
    // What the format keeps but does not model (a deck's other cards) is said too.
    let mut run = new_run();
    let read = registry.read_noted_into_run(&mut run, input, Some(format), &read_options)?;
    print_warnings(&mut run);
    let (mesh, unsupported) = (read.mesh, read.kept);
    let info = Info {
        path: input.display().to_string(),
        format: format.to_string(),
        points: mesh.points().len(),
        dimension: mesh.dimension(),
        cells: mesh
            .cell_counts()
            .into_iter()
            .map(|(t, n)| (t.name().to_string(), n))
            .collect(),
        bounds: mesh.bounds(),
        sets: Sets {
            point: mesh
                .point_sets()
                .iter()
                .map(|(k, v)| (k.clone(), v.len()))
                .collect(),
            cell: mesh
                .cell_sets()
                .iter()
                .map(|(k, v)| (k.clone(), v.len()))
                .collect(),
        },
        point_data: mesh.point_data().iter().map(|f| f.name.clone()).collect(),
        cell_data: mesh.cell_data().iter().map(|f| f.name.clone()).collect(),
        unsupported_cards: unsupported,
        structure: mesh.structure(),
    };
    if json {
        outln!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        outln!("{} ({})", info.path, info.format);
        outln!("  points     {}", info.points);
        outln!("  dimension  {}", info.dimension);
        if let Some([i, j, k]) = info.structure {
            outln!("  structured {i} x {j} x {k} points");
        }
        for (t, n) in &info.cells {
            outln!("  {t:<10} {n}");
        }
        if let Some(b) = info.bounds {
            outln!(
                "  bounds     [{}, {}, {}] .. [{}, {}, {}]",
                b[0][0],
                b[0][1],
                b[0][2],
                b[1][0],
                b[1][1],
                b[1][2]
            );
        }
        for (k, n) in &info.sets.point {
            outln!("  point set  {k}: {n}");
        }
        for (k, n) in &info.sets.cell {
            outln!("  cell set   {k}: {n}");
        }
        if !info.unsupported_cards.is_empty() {
            let list: Vec<String> = info
                .unsupported_cards
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            outln!("  kept, not modelled: {}", list.join(", "));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn formats(registry: &Registry, json: bool) -> anyhow::Result<ExitCode> {
    #[derive(Serialize)]
    struct Row<'a> {
        name: &'a str,
        description: &'a str,
        extensions: &'a [&'a str],
        read: bool,
        write: bool,
        write_options: BTreeMap<&'a str, &'a str>,
        read_options: BTreeMap<&'a str, &'a str>,
    }
    let rows: Vec<Row> = registry
        .formats()
        .map(|f| {
            let i = f.info();
            Row {
                name: i.name,
                description: i.description,
                extensions: i.extensions,
                read: i.can_read,
                write: i.can_write,
                write_options: i.write_options.iter().copied().collect(),
                read_options: i.read_options.iter().copied().collect(),
            }
        })
        .collect();
    if json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        outln!(
            "{:<8} {:<5} {:<5} {:<28} description",
            "name",
            "read",
            "write",
            "extensions"
        );
        for r in &rows {
            outln!(
                "{:<8} {:<5} {:<5} {:<28} {}",
                r.name,
                if r.read { "yes" } else { "no" },
                if r.write { "yes" } else { "no" },
                r.extensions.join(" "),
                r.description
            );
            for (k, v) in &r.read_options {
                outln!("{:<8} -I {k}=  {v}", "");
            }
            for (k, v) in &r.write_options {
                outln!("{:<8} -O {k}=  {v}", "");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    /// Issue 18: every option and positional of every command says what it is in
    /// `--help` (and so in the manual page).
    #[test]
    fn every_argument_has_help_text() {
        let command = <super::Cli as clap::CommandFactory>::command();
        let mut missing = Vec::new();
        for sub in command.get_subcommands() {
            for arg in sub.get_arguments() {
                let id = arg.get_id().as_str();
                if id != "help" && id != "version" && arg.get_help().is_none() {
                    missing.push(format!("{} {id}", sub.get_name()));
                }
            }
        }
        assert!(missing.is_empty(), "no help text: {missing:?}");
    }
}
