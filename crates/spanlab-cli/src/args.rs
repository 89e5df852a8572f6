//! The command-line grammar (clap derive), kept apart from what the commands do.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use spanlab_model::{SolverKind, Unit};
use spanlab_workbench::analyze::AnalyzeRequest;
use spanlab_workbench::load::LoadRequest;
use spanlab_workbench::modes::{Excitation, Method, ModalOverrides, ModesRequest, parse_band};
use spanlab_workbench::recording::RecordingRequest;
use spanlab_workbench::simulate::{SimulateRequest, TmdChoice as Tmd};

/// spanlab: a structural-health-monitoring workbench for bridge spans with tuned mass dampers.
#[derive(Debug, Parser)]
#[command(
    name = "spanlab",
    version,
    after_help = "Examples:\n  spanlab run pipelines/paper.toml            # the paper's Figures 4-7, figures, .rrd, summary\n  spanlab validate                             # closed-form checks of the model\n  spanlab eigen --json\n  spanlab design\n  spanlab simulate --out out/paper.csv --rrd out/paper.rrd --set moving_mass.mass_kg=18\n  spanlab simulate --tmd den-hartog --solver zoh --spawn\n  spanlab analyze out/paper.csv --trace --rrd out/analysis.rrd --json"
)]
pub struct Cli {
    /// Options every command shares.
    #[command(flatten)]
    pub global: GlobalArgs,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Flags that mean the same thing for every command.
#[derive(Debug, Args)]
pub struct GlobalArgs {
    /// Configuration file (default: ./workspace.toml if present, else the embedded defaults).
    #[arg(long, global = true, value_name = "PATH")]
    pub config: Option<PathBuf>,
    /// Override a configuration field, e.g. --set moving_mass.mass_kg=18 or
    /// --set tmds.0.position_m=3.1 (repeatable).
    #[arg(long = "set", global = true, value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long, global = true)]
    pub json: bool,
    /// Only errors on stderr.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// More detail on stderr.
    #[arg(short, long, global = true)]
    pub verbose: bool,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate the configured crossing and write the acceleration channels as CSV.
    #[command(
        after_help = "Examples:\n  spanlab simulate --out out/paper.csv --solver default --tmd configured --json\n  spanlab simulate --rrd out/paper.rrd --connect   # save and stream to a running viewer"
    )]
    Simulate(SimulateArgs),
    /// Frozen-time eigen-analysis with and without the TMDs (mass optionally held on the span).
    #[command(after_help = "Example:\n  spanlab eigen --mass-at-m 2.915 --json")]
    Eigen(EigenArgs),
    /// Optimal TMD parameters by the paper's Table 1 rules for the configured beam and TMD mass.
    #[command(after_help = "Example:\n  spanlab design --json")]
    Design,
    /// Feature table (Parquet or CSV) of records or manifests, for classifiers.
    #[command(
        after_help = "Examples:\n  spanlab features datasets/paper-reference/manifest.toml --out out/features.parquet\n  spanlab features rec.csv --out out/f.csv --window-s 8"
    )]
    Features(FeaturesArgs),
    /// Labelled scenario sweep: simulate, measure, featurise, write Hive-partitioned Parquet.
    #[command(
        after_help = "Examples:\n  spanlab sweep --out out/sweep --n 10000 --seed 7\n  spanlab sweep --out /shared/sweep --n 100000 --shard 3/16   # one of 16 machines"
    )]
    Sweep(SweepArgs),
    /// Generate a shipped data set (`paper-reference`: the paper's Figure 4-7 cases).
    #[command(
        after_help = "Example:\n  spanlab dataset paper-reference --out datasets/paper-reference"
    )]
    Dataset(DatasetArgs),
    /// Analyse acceleration records (CSV, LabVIEW LVM, Parquet, or a data set manifest): the
    /// blind TMD decision on their modes, and each channel's PSD split.
    #[command(
        after_help = "Examples:\n  spanlab analyze out/paper.csv --json\n  spanlab analyze rec.csv --fs 400 --unit g --f0-hz 9.8 --channel a0 --rrd out/rec.rrd\n  spanlab analyze datasets/paper-reference/manifest.toml --out out/features.parquet"
    )]
    Analyze(AnalyzeArgs),
    /// Run a declarative pipeline (pipelines/NAME.toml): simulate, sensor, analyze, identify,
    /// features, log, figures and report stages.
    #[command(
        after_help = "Examples:\n  spanlab run pipelines/paper.toml\n  spanlab run pipelines/classifier-dataset.toml --out out/train\n  spanlab run pipelines/real-bridge.toml --connect"
    )]
    Run(RunArgs),
    /// Operational modal analysis of records: SSI-cov with a stabilisation diagram and
    /// automatic mode selection (or FDD, EFDD): frequencies, damping ratios, mode shapes.
    #[command(
        after_help = "Examples:\n  spanlab modes ../shared/datasets/real/usc-footbridge-a-hammer/VI0.txt --band 5:40 --json\n  spanlab modes rec.parquet --orders 2:80:2 --block-rows 40 --out diagram.png --rrd modes.rrd\n  spanlab modes rec.csv --method efdd --pick 11.9,17.4"
    )]
    Modes(ModesArgs),
    /// Check the model against closed forms and independent references; prints expected
    /// against obtained values with a pass or fail per row (exit status 1 on any failure).
    /// The checks run on their own reference cases: --config and --set do not change them.
    #[command(after_help = "Example:\n  spanlab validate --json")]
    Validate(ValidateArgs),
    /// Draw the labelled development set of the blind TMD decision from its spec, decide
    /// every record blind (or with a prior on its bare f1: --prior-error) and report
    /// accuracy by family, calibration and estimate errors.
    #[command(
        after_help = "Examples:\n  spanlab detection-set datasets/tmd-detection.toml --seed 2\n  spanlab detection-set datasets/tmd-detection.toml --records 200 --calibrate --json"
    )]
    DetectionSet(DetectionSetArgs),
    /// Many records of one structure in time order (files in name order, or a manifest with
    /// `time_s` labels): the blind decision on each, a table of f_t and ξ_t record by record
    /// and a figure of them over time.
    #[command(
        after_help = "Example:\n  spanlab monitor records/*.parquet --out out/monitor.parquet --figure out/monitor.png"
    )]
    Monitor(MonitorArgs),
}

impl Command {
    /// The files the command reads that no output may replace: its records (and manifests),
    /// its pipeline or its spec.
    pub fn inputs(&self) -> Vec<&std::path::Path> {
        fn files(r: &ReadArgs) -> Vec<&std::path::Path> {
            r.files.iter().map(PathBuf::as_path).collect()
        }
        match self {
            Command::Analyze(a) => files(&a.input.read),
            Command::Features(a) => files(&a.input.read),
            Command::Modes(a) => files(&a.read),
            Command::Monitor(a) => files(&a.read),
            Command::Run(a) => vec![a.pipeline.as_path()],
            Command::DetectionSet(a) => vec![a.spec.as_path()],
            Command::Sweep(a) => a.spec.iter().map(PathBuf::as_path).collect(),
            _ => Vec::new(),
        }
    }
}

/// `spanlab monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// The records and how to read them.
    #[command(flatten)]
    pub read: ReadArgs,
    /// A prior on the bare structure's fundamental, Hz (default: identify.f0_hz).
    #[arg(long, value_name = "F")]
    pub f0_hz: Option<f64>,
    /// The table: FILE.parquet or FILE.csv.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The figure of f_t and ξ_t over time (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub figure: Option<PathBuf>,
}

/// `spanlab detection-set`.
#[derive(Debug, Args)]
pub struct DetectionSetArgs {
    /// The spec (TOML).
    pub spec: PathBuf,
    /// Records to draw (default: the spec's).
    #[arg(long)]
    pub records: Option<usize>,
    /// Seed of the draw (default: the spec's, the development draw).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Decide with a prior on each record's bare f1, off by up to ±FRACTION (uniform), as
    /// `analyze --f0-hz` would (default: the spec's `prior_error`; none: blind).
    #[arg(long, value_name = "FRACTION")]
    pub prior_error: Option<f64>,
    /// Fit the calibration σ(a·LLR + b) on this draw and report with it (else the
    /// detector's own calibration).
    #[arg(long)]
    pub calibrate: bool,
    /// Also write every record's outcome and the report as JSON to FILE.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// Also write the drawn records as Parquet into DIR (for a look at a few).
    #[arg(long, value_name = "DIR")]
    pub write_records: Option<PathBuf>,
}

/// Where a run's Rerun recording goes (shared by every command that records).
#[derive(Debug, Clone, Args, Default)]
pub struct RecordingArgs {
    /// Save the Rerun recording to FILE.rrd (written to a temporary, renamed when complete).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Stream the recording live to a running viewer [default URL:
    /// rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1,
          default_missing_value = "rerun+http://127.0.0.1:9876/proxy",
          value_parser = spanlab_workbench::recording::viewer_url)]
    pub connect: Option<String>,
    /// Start a viewer (`rerun` on PATH) and stream the recording to it.
    #[arg(long)]
    pub spawn: bool,
}

/// Which TMDs a simulation carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TmdChoice {
    /// The TMDs of the configuration.
    Configured,
    /// A bare span.
    None,
    /// The configured TMDs' masses and positions, tuned by Den Hartog as in the paper's Table 3.
    DenHartog,
}

/// Which solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// Converged Magnus-4 integrator of the time-varying system.
    Default,
    /// The paper's frozen-step scheme, solved exactly (matrix exponential).
    Zoh,
    /// The paper's own method (Laplace domain, Talbot inversion).
    Paper,
}

/// `spanlab simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Output record: FILE.csv (time_s, then acc_<station>_m_per_s2 per station, then each
    /// TMD's total acceleration) or FILE.parquet (spanlab's record: channel kinds kept, so a
    /// TMD's channel reads back as a TMD's, not as a station's).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Solver (default: the configuration's `solver.method`).
    #[arg(long, value_enum)]
    pub solver: Option<SolverChoice>,
    /// TMDs to simulate with.
    #[arg(long, value_enum, default_value_t = TmdChoice::Configured)]
    pub tmd: TmdChoice,
    /// Recording outputs.
    #[command(flatten)]
    pub recording: RecordingArgs,
}

/// `spanlab eigen`.
#[derive(Debug, Args)]
pub struct EigenArgs {
    /// Hold the moving mass at this position (m from the entry support); default: no mass.
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub mass_at_m: Option<f64>,
}

/// Units of input acceleration columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum UnitChoice {
    /// m/s².
    #[value(name = "m/s2")]
    MPerS2,
    /// Standard gravity, 9.80665 m/s².
    G,
}

/// How records are read (shared by `analyze`, `features` and `modes`).
#[derive(Debug, Args)]
pub struct ReadArgs {
    /// Records: CSV (a header row, or --columns), LabVIEW LVM text, Parquet, or a data set
    /// manifest (`manifest.toml`); a `time_s` column (LVM: `X_Value`) gives the time base.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Use only these channels (repeatable; default: every column but time_s).
    #[arg(long = "channel", value_name = "NAME")]
    pub channels: Vec<String>,
    /// Unit of the acceleration columns whose file does not give one (an LVM file's
    /// `Y_Unit_Label` row does, channel by channel).
    #[arg(long, value_enum, default_value_t = UnitChoice::MPerS2)]
    pub unit: UnitChoice,
    /// Sampling rate in Hz, for files without a `time_s` column.
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Column names for CSV files without a header row, comma-separated (`time_s` marks
    /// the time column), e.g. --columns time_s,a0.
    #[arg(long, value_name = "NAMES")]
    pub columns: Option<String>,
    /// Resample unevenly sampled records onto a uniform grid instead of refusing them.
    #[arg(long)]
    pub resample: bool,
}

/// Records to identify a TMD in (`analyze` and `features`).
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The records and how to read them.
    #[command(flatten)]
    pub read: ReadArgs,
    /// A prior on the bare structure's fundamental in Hz, from design or a baseline test
    /// (default: identify.f0_hz; "auto" there assumes nothing about the structure).
    #[arg(long, value_name = "F")]
    pub f0_hz: Option<f64>,
    /// The prior's tolerance, a fraction of f0 (default: identify.f0_tolerance, 0.05).
    #[arg(long, value_name = "FRACTION")]
    pub f0_tolerance: Option<f64>,
    /// Seconds of free vibration at the end of each record for the tail test (0: none;
    /// default: the configuration's identify.tail_s, 2.5 s).
    #[arg(long, value_name = "S")]
    pub tail_s: Option<f64>,
}

/// `spanlab features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// Inputs and how to read them.
    #[command(flatten)]
    pub input: RecordArgs,
    /// Output table: FILE.parquet or FILE.csv.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also one row per window of this many seconds (hop: half a window; at least 4 s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub window_s: Option<f64>,
    /// Also the record-level table (one row per record: its modes, the blind decision, the
    /// PSD plateau): FILE.parquet or FILE.csv.
    #[arg(long, value_name = "FILE")]
    pub record_out: Option<PathBuf>,
}

/// `spanlab sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Output folder: features/shard=<i>/part-0.parquet (and records/shard=<i>/ with --records).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Sweep specification (TOML: n, seed, ranges, or a [grid]); flags override it.
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Number of random cases (not with a spec's [grid], which fixes its cases).
    #[arg(long)]
    pub n: Option<usize>,
    /// Seed of the draws and the sensor noise.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run only shard i of n (0-based, cases with index mod n = i), e.g. --shard 3/16.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Also write each measured record as Parquet.
    #[arg(long)]
    pub records: bool,
    /// Recording outputs (a summary of the sweep, one point per case).
    #[command(flatten)]
    pub recording: RecordingArgs,
}

/// Identification methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodChoice {
    /// Covariance-driven SSI with stabilisation and automatic mode selection.
    Ssi,
    /// Frequency-domain decomposition.
    Fdd,
    /// Enhanced FDD (damping from each mode's SDOF bell).
    Efdd,
}

/// Excitation models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExcitationChoice {
    /// Decide from the record's envelope.
    Auto,
    /// Stationary broadband (ambient) excitation.
    Ambient,
    /// A transient and its free decay (a hammer test).
    FreeDecay,
}

/// `spanlab modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// The records and how to read them.
    #[command(flatten)]
    pub read: ReadArgs,
    /// Method (default: the configuration's modal.method, ssi).
    #[arg(long, value_enum)]
    pub method: Option<MethodChoice>,
    /// Frequency band F1:F2 in Hz (default: the configuration's [analysis] band).
    #[arg(long, value_name = "F1:F2")]
    pub band: Option<String>,
    /// Model orders MIN:MAX:STEP of the SSI sweep (default: modal.orders, 2:60:2).
    #[arg(long, value_name = "MIN:MAX:STEP")]
    pub orders: Option<String>,
    /// Block rows of the Toeplitz matrix (default: modal.block_rows, else from the band and
    /// the orders).
    #[arg(long, value_name = "I")]
    pub block_rows: Option<usize>,
    /// Take the modes nearest these frequencies (Hz, comma-separated) instead of selecting
    /// them automatically.
    #[arg(long, value_name = "F,...", value_delimiter = ',')]
    pub pick: Vec<f64>,
    /// Reference (projection) channels for SSI (repeatable; default: every channel).
    #[arg(long = "ref", value_name = "NAME")]
    pub references: Vec<String>,
    /// Excitation model (default: modal.excitation, auto).
    #[arg(long, value_enum)]
    pub excitation: Option<ExcitationChoice>,
    /// Do not estimate the spread over segments of long records.
    #[arg(long)]
    pub no_segments: bool,
    /// Write the stabilisation diagram as a PNG.
    #[arg(long, value_name = "FILE.png")]
    pub out: Option<PathBuf>,
    /// Recording outputs (the diagram, the spectrum, the mode shapes).
    #[command(flatten)]
    pub recording: RecordingArgs,
}

/// `spanlab run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The pipeline file (pipelines/NAME.toml).
    #[arg(value_name = "PIPELINE.toml")]
    pub pipeline: PathBuf,
    /// Output folder (default: the configuration's output.dir joined with the pipeline's name).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Recording outputs, in addition to the pipeline's own `log` stage file.
    #[command(flatten)]
    pub recording: RecordingArgs,
}

/// `spanlab validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Also write the table as JSON to FILE.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

/// `spanlab dataset`.
#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// Which data set.
    #[arg(value_enum)]
    pub name: DatasetName,
    /// Output folder (its manifest.toml and records).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Shipped data sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DatasetName {
    /// The paper's Figure 4-7 cases simulated by spanlab, with the G-Link-200 sensor model.
    PaperReference,
}

/// `spanlab analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Inputs and how to read them.
    #[command(flatten)]
    pub input: RecordArgs,
    /// Write the feature table of the analysed records (FILE.parquet or FILE.csv).
    #[arg(long, visible_alias = "features", value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Records of the configured crossing (starting when the mass enters, as `spanlab
    /// simulate` writes them): test them against the model's frozen-time frequency trace and
    /// decide by model updating of the configured TMD's frequency, damping and mass (set the
    /// crossing's mass and speed to the record's, e.g. --set moving_mass.speed_m_per_s=0.5).
    #[arg(long)]
    pub trace: bool,
    /// Recording outputs (one recording of every analysed record).
    #[command(flatten)]
    pub recording: RecordingArgs,
}

impl RecordingArgs {
    /// The workbench's recording request.
    pub fn request(&self) -> RecordingRequest {
        RecordingRequest {
            rrd: self.rrd.clone(),
            connect: self.connect.clone(),
            spawn: self.spawn,
        }
    }
}

impl SimulateArgs {
    /// The workbench's simulation request.
    pub fn request(&self) -> SimulateRequest {
        SimulateRequest {
            tmd: match self.tmd {
                TmdChoice::Configured => Tmd::Configured,
                TmdChoice::None => Tmd::None,
                TmdChoice::DenHartog => Tmd::DenHartog,
            },
            solver: self.solver.map(|c| match c {
                SolverChoice::Default => SolverKind::Default,
                SolverChoice::Zoh => SolverKind::Zoh,
                SolverChoice::Paper => SolverKind::Paper,
            }),
        }
    }
}

impl ReadArgs {
    /// The workbench's load request.
    pub fn load_request(&self) -> LoadRequest {
        LoadRequest {
            files: self.files.clone(),
            channels: self.channels.clone(),
            unit: match self.unit {
                UnitChoice::MPerS2 => Unit::MPerS2,
                UnitChoice::G => Unit::G,
            },
            fs_hz: self.fs,
            columns: self
                .columns
                .as_ref()
                .map(|c| c.split(',').map(|s| s.trim().to_string()).collect()),
            resample: self.resample,
        }
    }
}

impl AnalyzeArgs {
    /// The workbench's analyze request.
    pub fn request(&self) -> AnalyzeRequest {
        AnalyzeRequest {
            load: self.input.read.load_request(),
            f0_hz: self.input.f0_hz,
            f0_tolerance: self.input.f0_tolerance,
            tail_s: self.input.tail_s,
            trace: self.trace,
            features_out: self.out.clone(),
            recording: self.recording.request(),
        }
    }
}

impl ModesArgs {
    /// The workbench's modes request.
    pub fn request(&self) -> spanlab_workbench::Result<ModesRequest> {
        Ok(ModesRequest {
            load: self.read.load_request(),
            overrides: ModalOverrides {
                method: self.method.map(|m| match m {
                    MethodChoice::Ssi => Method::Ssi,
                    MethodChoice::Fdd => Method::Fdd,
                    MethodChoice::Efdd => Method::Efdd,
                }),
                band_hz: self.band.as_deref().map(parse_band).transpose()?,
                orders: self.orders.clone(),
                block_rows: self.block_rows,
                picks_hz: self.pick.clone(),
                excitation: self.excitation.map(|e| match e {
                    ExcitationChoice::Auto => Excitation::Auto,
                    ExcitationChoice::Ambient => Excitation::Ambient,
                    ExcitationChoice::FreeDecay => Excitation::FreeDecay,
                }),
                references: self.references.clone(),
                segments: self.no_segments.then_some(false),
            },
            figure: self.out.clone(),
            recording: self.recording.request(),
        })
    }
}
