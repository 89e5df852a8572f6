//! The workbench configuration, `workspace.toml`: the model's scenario (its sections at the
//! top level: `[beam]`, `[[tmds]]`, `[moving_mass]`, `[roughness]`, `[time]`,
//! `[[stations]]`) and the workbench's own sections (`[solver]`, `[sensor]`, `[analysis]`,
//! `[identify]`, `[visual]`, `[datasets]`, `[output]`); `--set key.path=value` overrides;
//! validation that names the file, the key and the allowed range.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use spanlab_identify::{AnalysisConfig, DetectionCriteria, IdentifyConfig};
use spanlab_modal::{Excitation, Method, ModalOptions, OrderRange, StabilityCriteria};
use spanlab_model::{Scenario, SolverOptions};
use spanlab_signal::SensorModel;

use crate::bail;
use crate::error::{Context, Result, WorkbenchError, invalid};

/// The defaults compiled into the binary: the repository's own `workspace.toml`.
pub const EMBEDDED_DEFAULTS: &str = include_str!("../../../workspace.toml");

/// The whole workbench configuration as it appears in `workspace.toml`: the scenario's
/// sections flattened in at the top level, then the workbench's.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct WorkspaceConfig {
    /// The model scenario: beam, TMDs, moving mass, roughness, time grid, stations.
    #[serde(flatten)]
    pub scenario: Scenario,
    /// Solver.
    pub solver: SolverOptions,
    /// The accelerometer model applied by `sensor` stages, sweeps and data sets.
    pub sensor: SensorModel,
    /// Spectral-analysis defaults (window, overlap, bands).
    pub analysis: AnalysisConfig,
    /// Identification defaults.
    pub identify: IdentifySettings,
    /// Operational modal analysis defaults (`modes`).
    pub modal: ModalSettings,
    /// Recording (Rerun) defaults.
    pub visual: VisualSettings,
    /// Data-set locations.
    pub datasets: DatasetLocations,
    /// Where outputs go.
    pub output: OutputSettings,
}

/// The workbench's own sections (everything else at the top level is the scenario's).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
struct Sections {
    solver: SolverOptions,
    sensor: SensorModel,
    analysis: AnalysisConfig,
    identify: IdentifySettings,
    modal: ModalSettings,
    visual: VisualSettings,
    datasets: DatasetLocations,
    output: OutputSettings,
}

/// The names of [`Sections`]' fields, in file order.
const SECTIONS: [&str; 8] = [
    "solver", "sensor", "analysis", "identify", "modal", "visual", "datasets", "output",
];

impl<'de> Deserialize<'de> for WorkspaceConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        from_value(v).map_err(serde::de::Error::custom)
    }
}

/// The `[identify]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifySettings {
    /// The bare structure's fundamental: `"auto"` (the default: `analyze` assumes nothing
    /// about the structure) or a number of Hz, a prior from design or a baseline test.
    pub f0_hz: F0Setting,
    /// Relative tolerance of an f0 prior (one standard deviation), e.g. 0.05.
    pub f0_tolerance: f64,
    /// Search band as multiples of f_s: [low, high].
    pub band: [f64; 2],
    /// Seconds of free vibration at the end of a record for the tail test (0: none).
    pub tail_s: f64,
    /// The most a natural mode of the structure is damped as identified (a damping ratio):
    /// a lone mode of one shape damped beyond it, with 2 or more stations, is read as a TMD
    /// pair merged into one mode
    /// ([`spanlab_identify::DetectionCriteria::natural_damping_ceiling`]). 1 turns that test off.
    pub natural_damping_ceiling: f64,
    /// The factor within which natural modes of one structure are damped alike: a lone mode
    /// damped beyond it times its other modes' median, with 2 or more stations, is read as
    /// a TMD pair merged into one mode
    /// ([`spanlab_identify::DetectionCriteria::relative_damping_ceiling`]). Raise it for a
    /// structure whose modes are known to be damped unevenly; 1000 turns that test off.
    pub relative_damping_ceiling: f64,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        let d = IdentifyConfig::default();
        Self {
            f0_hz: F0Setting::Auto,
            f0_tolerance: 0.05,
            band: [d.band_low, d.band_high],
            tail_s: d.tail_s,
            natural_damping_ceiling: DetectionCriteria::default().natural_damping_ceiling,
            relative_damping_ceiling: DetectionCriteria::default().relative_damping_ceiling,
        }
    }
}

/// `identify.f0_hz`: `"auto"` or a number of Hz.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum F0Setting {
    /// Blind: nothing assumed about the structure.
    #[default]
    Auto,
    /// A prior on the bare fundamental, Hz.
    Hz(f64),
}

impl F0Setting {
    /// The number, when one is set.
    pub fn hz(&self) -> Option<f64> {
        match self {
            F0Setting::Auto => None,
            F0Setting::Hz(f) => Some(*f),
        }
    }
}

impl Serialize for F0Setting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            F0Setting::Auto => s.serialize_str("auto"),
            F0Setting::Hz(f) => s.serialize_f64(*f),
        }
    }
}

impl<'de> Deserialize<'de> for F0Setting {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Int(i64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(f) => Ok(F0Setting::Hz(f)),
            Raw::Int(i) => Ok(F0Setting::Hz(i as f64)),
            Raw::Text(t) if t == "auto" => Ok(F0Setting::Auto),
            Raw::Text(t) => Err(serde::de::Error::custom(format!(
                "identify.f0_hz = \"{t}\": write \"auto\" or a number of Hz"
            ))),
        }
    }
}

/// The `[modal]` table: the defaults of operational modal analysis (`spanlab modes`,
/// `modes` stages), which their options override. Tolerances are relative (fractions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModalSettings {
    /// Method: "ssi", "fdd" or "efdd".
    pub method: Method,
    /// SSI model orders `MIN:MAX:STEP`.
    pub orders: String,
    /// Block rows of the SSI Toeplitz matrix; absent: from the band and the orders.
    pub block_rows: Option<usize>,
    /// Excitation model: "auto", "ambient" or "free-decay".
    pub excitation: Excitation,
    /// A stable pole's largest relative frequency change from the previous order.
    pub frequency_tolerance: f64,
    /// Its largest relative damping change.
    pub damping_tolerance: f64,
    /// Its largest 1 − MAC to the previous order's pole.
    pub mac_tolerance: f64,
    /// Physical poles have 0 < ξ ≤ this.
    pub max_damping_ratio: f64,
    /// And a modal phase collinearity of at least this.
    pub min_mpc: f64,
    /// A mode's cluster of stable poles spans at least this fraction of the orders.
    pub min_order_fraction: f64,
    /// Divide each channel by its standard deviation before SSI (shapes scaled back).
    pub scale_channels: bool,
    /// Estimate each mode's spread over segments of long records too.
    pub segments: bool,
}

impl Default for ModalSettings {
    fn default() -> Self {
        let o = ModalOptions::default();
        Self {
            method: o.method,
            orders: format!(
                "{}:{}:{}",
                o.ssi.orders.min, o.ssi.orders.max, o.ssi.orders.step
            ),
            block_rows: o.ssi.block_rows,
            excitation: o.excitation,
            frequency_tolerance: o.criteria.frequency,
            damping_tolerance: o.criteria.damping,
            mac_tolerance: o.criteria.mac,
            max_damping_ratio: o.criteria.max_damping_ratio,
            min_mpc: o.criteria.min_mpc,
            min_order_fraction: o.clustering.min_order_fraction,
            scale_channels: o.ssi.scale_channels,
            segments: o.segments,
        }
    }
}

impl ModalSettings {
    /// The analysis options these settings give; errors name the key.
    pub fn options(&self) -> std::result::Result<ModalOptions, String> {
        let orders = OrderRange::parse(&self.orders)
            .map_err(|_| format!("modal.orders = \"{}\": write MIN:MAX:STEP with 2 <= MIN <= MAX and STEP >= 1, e.g. \"2:60:2\"", self.orders))?;
        let unit = |key: &str, v: f64, lo_open: bool| -> std::result::Result<(), String> {
            let ok = v.is_finite() && v <= 1.0 && if lo_open { v > 0.0 } else { v >= 0.0 };
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "modal.{key} = {v}: must lie in {}0, 1] (a fraction)",
                    if lo_open { "(" } else { "[" }
                ))
            }
        };
        unit("frequency_tolerance", self.frequency_tolerance, true)?;
        unit("damping_tolerance", self.damping_tolerance, true)?;
        unit("mac_tolerance", self.mac_tolerance, true)?;
        unit("max_damping_ratio", self.max_damping_ratio, true)?;
        unit("min_mpc", self.min_mpc, false)?;
        unit("min_order_fraction", self.min_order_fraction, false)?;
        if self.block_rows == Some(0) {
            return Err(
                "modal.block_rows = 0: give at least 1, or leave it out (automatic)".into(),
            );
        }
        let mut o = ModalOptions {
            method: self.method,
            excitation: self.excitation,
            segments: self.segments,
            ..ModalOptions::default()
        };
        o.ssi.orders = orders;
        o.ssi.block_rows = self.block_rows;
        o.ssi.scale_channels = self.scale_channels;
        o.criteria = StabilityCriteria {
            frequency: self.frequency_tolerance,
            damping: self.damping_tolerance,
            mac: self.mac_tolerance,
            max_damping_ratio: self.max_damping_ratio,
            min_mpc: self.min_mpc,
        };
        o.clustering.min_order_fraction = self.min_order_fraction;
        Ok(o)
    }
}

/// The `[visual]` table: how recordings draw the structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisualSettings {
    /// Minimum frames per second of the animated beam.
    pub min_fps: f64,
    /// Points along the span of the drawn shape.
    pub shape_points: usize,
    /// Deflection exaggeration; 0 picks a round factor automatically.
    pub exaggeration: f64,
    /// Seconds of the record the beam is animated over, from its start.
    pub animated_s: f64,
}

impl Default for VisualSettings {
    fn default() -> Self {
        Self {
            min_fps: 30.0,
            shape_points: 97,
            exaggeration: 0.0,
            animated_s: 60.0,
        }
    }
}

/// The `[datasets]` table: where data sets live (relative paths from the working folder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetLocations {
    /// The shipped paper-reference data set.
    pub paper_reference: PathBuf,
    /// The measured footbridge records (not shipped; CC BY-SA 4.0).
    pub real: PathBuf,
}

impl Default for DatasetLocations {
    fn default() -> Self {
        Self {
            paper_reference: PathBuf::from("datasets/paper-reference"),
            real: PathBuf::from("../shared/datasets/real"),
        }
    }
}

/// The `[output]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSettings {
    /// Folder pipelines write into (each pipeline in `DIR/NAME/`).
    pub dir: PathBuf,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("out"),
        }
    }
}

impl WorkspaceConfig {
    /// Checks what serde cannot. The scenario checks itself (physical ranges, and an output
    /// grid that resolves every mode kept), and so do the sensor model's and the analysis'
    /// sections; the rest is checked here. Each error names the key and the allowed range.
    /// (Whether the sensor's rate divides the simulation's is checked by the commands that
    /// apply the sensor model.)
    pub fn validate(&self) -> std::result::Result<(), String> {
        let s = &self.scenario;
        s.validate().map_err(|e| e.to_string())?;
        s.check_output_rate().map_err(|e| e.to_string())?;
        self.sensor.validate().map_err(|e| e.to_string())?;
        self.analysis.validate()?;
        self.modal.options()?;
        let [lo, hi] = self.identify.band;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < 1.0 && 1.0 < hi) {
            return Err(format!(
                "identify.band = [{lo}, {hi}]: must bracket f_s, as 0 < low < 1 < high (multiples of f_s)"
            ));
        }
        if let Some(f) = self.identify.f0_hz.hz()
            && !(f.is_finite() && f > 0.0)
        {
            return Err(format!(
                "identify.f0_hz = {f}: must be a positive number of Hz, or \"auto\""
            ));
        }
        let tol = self.identify.f0_tolerance;
        if !(tol.is_finite() && tol > 0.0 && tol <= 0.5) {
            return Err(format!(
                "identify.f0_tolerance = {tol}: must lie in (0, 0.5] (a fraction of f0, e.g. 0.05)"
            ));
        }
        if !(self.identify.tail_s.is_finite() && self.identify.tail_s >= 0.0) {
            return Err(format!(
                "identify.tail_s = {}: must be ≥ 0 s (0 turns the tail test off)",
                self.identify.tail_s
            ));
        }
        let ceiling = self.identify.natural_damping_ceiling;
        if !(ceiling.is_finite() && ceiling > 0.0 && ceiling <= 1.0) {
            return Err(format!(
                "identify.natural_damping_ceiling = {ceiling}: must lie in (0, 1] (a damping \
                 ratio, e.g. 0.03; 1 turns the damping ceiling off)"
            ));
        }
        let relative = self.identify.relative_damping_ceiling;
        if !(relative.is_finite() && (1.0..=1000.0).contains(&relative)) {
            return Err(format!(
                "identify.relative_damping_ceiling = {relative}: must lie in [1, 1000] (a factor \
                 on the other modes' median damping, e.g. 4; 1000 turns the test off)"
            ));
        }
        let v = &self.visual;
        if !(v.min_fps.is_finite() && v.min_fps > 0.0 && v.min_fps <= 1000.0) {
            return Err(format!(
                "visual.min_fps = {}: must lie in (0, 1000]",
                v.min_fps
            ));
        }
        if v.shape_points < 3 || v.shape_points > 10_000 {
            return Err(format!(
                "visual.shape_points = {}: must lie in [3, 10000]",
                v.shape_points
            ));
        }
        if !(v.animated_s.is_finite() && v.animated_s > 0.0) {
            return Err(format!(
                "visual.animated_s = {}: must be > 0 s (the seconds of the record the beam is animated over)",
                v.animated_s
            ));
        }
        if !(v.exaggeration.is_finite() && v.exaggeration >= 0.0) {
            return Err(format!(
                "visual.exaggeration = {}: must be ≥ 0 (0: automatic)",
                v.exaggeration
            ));
        }
        if self.output.dir.as_os_str().is_empty() {
            return Err("output.dir is empty: give a folder, e.g. \"out\"".into());
        }
        Ok(())
    }

    /// The sensor model, checked against the simulation rate it will sample (its rate must
    /// divide 1/time.dt_s): for the commands that apply it.
    pub fn sensor_for_simulation(&self) -> Result<SensorModel> {
        self.sensor
            .check_input_rate(1.0 / self.scenario.time.dt_s)
            .map_err(|e| invalid(format!("{e} (1/time.dt_s)")))?;
        Ok(self.sensor.clone())
    }

    /// The bare span's fundamental in Hz for the runs the workbench simulates (it knows
    /// their structure): `identify.f0_hz` when a number, else the model's.
    pub fn f0_hz(&self) -> Result<f64> {
        match self.identify.f0_hz.hz() {
            Some(f) => Ok(f),
            None => Ok(spanlab_model::frozen_modes(&self.scenario, None, false)?.frequencies_hz[0]),
        }
    }

    /// The configured prior on the bare fundamental (None for `identify.f0_hz = "auto"`).
    pub fn f0_prior(&self) -> Option<spanlab_identify::F0Prior> {
        self.identify
            .f0_hz
            .hz()
            .map(|f0_hz| spanlab_identify::F0Prior {
                f0_hz,
                tolerance: self.identify.f0_tolerance,
            })
    }

    /// The blind decision's criteria with the configured natural-damping and
    /// relative-damping ceilings.
    pub fn detection_criteria(&self) -> DetectionCriteria {
        DetectionCriteria {
            natural_damping_ceiling: self.identify.natural_damping_ceiling,
            relative_damping_ceiling: self.identify.relative_damping_ceiling,
            ..DetectionCriteria::default()
        }
    }

    /// Identification settings with the configured band and tail.
    pub fn identify_config(&self) -> Result<IdentifyConfig> {
        Ok(IdentifyConfig {
            f0_hz: self.f0_hz()?,
            band_low: self.identify.band[0],
            band_high: self.identify.band[1],
            tail_s: self.identify.tail_s,
            ..IdentifyConfig::default()
        })
    }

    /// The 3D scene settings of recordings.
    pub fn scene_options(&self) -> spanlab_rerun::SceneOptions {
        spanlab_rerun::SceneOptions {
            min_fps: self.visual.min_fps,
            shape_points: self.visual.shape_points,
            exaggeration: (self.visual.exaggeration > 0.0).then_some(self.visual.exaggeration),
            animated_s: self.visual.animated_s,
        }
    }

    /// This configuration with `--set`-style overrides applied, validated.
    pub fn with_sets(&self, sets: &[String]) -> Result<Self> {
        let mut value = toml::Value::try_from(self)
            .map_err(|e| invalid(format!("re-encoding the configuration: {e}")))?;
        for s in sets {
            apply_set(&mut value, s).with_context(|| format!("in set = \"{s}\""))?;
        }
        let cfg = from_value(value).map_err(invalid)?;
        cfg.validate().map_err(invalid)?;
        Ok(cfg)
    }
}

/// Where the configuration came from, for messages.
#[derive(Debug, Clone)]
pub enum Source {
    /// A file on disk.
    File(PathBuf),
    /// The defaults compiled into the binary.
    Embedded,
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::File(p) => write!(f, "{}", p.display()),
            Source::Embedded => write!(f, "the embedded defaults"),
        }
    }
}

/// Loads the configuration: `config` (must exist), else `./workspace.toml`, else the
/// embedded defaults; then applies each `--set` and validates.
pub fn load(config: Option<&Path>, sets: &[String]) -> Result<(WorkspaceConfig, Source)> {
    let (text, source) = match config {
        Some(p) => (
            std::fs::read_to_string(p).map_err(|e| {
                invalid(format!(
                    "cannot read the configuration file {} given with --config: check the path ({e})",
                    p.display()
                ))
            })?,
            Source::File(p.to_path_buf()),
        ),
        None => {
            let local = Path::new("workspace.toml");
            if local.is_file() {
                (
                    std::fs::read_to_string(local)
                        .map_err(|e| invalid(format!("cannot read {}: {e}", local.display())))?,
                    Source::File(local.to_path_buf()),
                )
            } else {
                (EMBEDDED_DEFAULTS.to_string(), Source::Embedded)
            }
        }
    };
    let table: toml::Table = toml::from_str(&text).map_err(|e| {
        invalid(format!(
            "{source}: not valid TOML: {}",
            e.to_string().trim_end()
        ))
    })?;
    let mut table = table;
    if let Source::File(p) = &source {
        resolve_beside(&mut table, p);
    }
    let mut value = toml::Value::Table(table);
    for s in sets {
        apply_set(&mut value, s).with_context(|| format!("in --set {s}"))?;
    }
    // A value given with --set is the user's, not the file's: say where it came from.
    let origin = if sets.is_empty() {
        source.to_string()
    } else {
        format!(
            "{source} with {}",
            sets.iter()
                .map(|s| format!("--set {s}"))
                .collect::<Vec<_>>()
                .join(" ")
        )
    };
    let cfg = from_value(value).map_err(|e| invalid(format!("{origin}: {e}")))?;
    cfg.validate()
        .map_err(|e| invalid(format!("{origin}: {e}")))?;
    Ok((cfg, source))
}

/// A configuration file's relative `structure.modes_from` names a file beside it, not in the
/// working folder (the only such key: `[datasets]` and `[output]` folders stay relative to
/// the working folder); a path given with `--set` stays the command line's.
fn resolve_beside(table: &mut toml::Table, config: &Path) {
    let Some(dir) = config.parent().filter(|d| !d.as_os_str().is_empty()) else {
        return;
    };
    if let Some(toml::Value::Table(st)) = table.get_mut("structure")
        && let Some(toml::Value::String(from)) = st.get_mut("modes_from")
        && !from.is_empty()
        && Path::new(from.as_str()).is_relative()
    {
        *from = dir.join(from.as_str()).to_string_lossy().into_owned();
    }
}

/// Deserialises `value`, naming the key of the first error (`beam.length_m`) and reminding
/// that keys carry their unit.
fn strict<T: serde::de::DeserializeOwned>(value: toml::Value) -> std::result::Result<T, String> {
    serde_path_to_error::deserialize::<_, T>(value).map_err(|e| {
        let path = spanlab_data::dotted_key(e.path());
        let msg = e.inner().message().trim_end().to_string();
        let hint = if msg.starts_with("invalid type") {
            " (keys carry their unit: _m metres, _kg, _hz, _s, _pa, _n_per_m, _m_per_s; give a bare \
             number in that unit)"
        } else {
            ""
        };
        // The scenario's sections are flattened into the workbench's: serde names only
        // theirs when a top-level key is unknown.
        let hint = if msg.starts_with("unknown field") && !path.contains('.') {
            format!(
                "{hint}, or one of the workbench's: `{}`",
                SECTIONS.join("`, `")
            )
        } else {
            hint.to_string()
        };
        if path.is_empty() {
            format!("{msg}{hint}")
        } else {
            format!("key `{path}`: {msg}{hint}")
        }
    })
}

/// Deserialises a configuration: the workbench's sections, and the scenario from every
/// other top-level key (so an unknown key is the scenario's error, naming it).
pub fn from_value(value: toml::Value) -> std::result::Result<WorkspaceConfig, String> {
    let toml::Value::Table(mut table) = value else {
        return Err("the configuration must be a TOML table".into());
    };
    let mut sections = toml::Table::new();
    for k in SECTIONS {
        if let Some(v) = table.remove(k) {
            sections.insert(k.to_string(), v);
        }
    }
    import_modes(&mut table)?;
    // A file lists its TMDs and stations: none listed is none (a bare span, no stations),
    // not the model's defaults.
    for k in ["tmds", "stations"] {
        table
            .entry(k)
            .or_insert_with(|| toml::Value::Array(Vec::new()));
    }
    let scenario: Scenario = strict(toml::Value::Table(table))?;
    let s: Sections = strict(toml::Value::Table(sections))?;
    Ok(WorkspaceConfig {
        scenario,
        solver: s.solver,
        sensor: s.sensor,
        analysis: s.analysis,
        identify: s.identify,
        modal: s.modal,
        visual: s.visual,
        datasets: s.datasets,
        output: s.output,
    })
}

/// `structure.modes_from = "modes.json"`: the modes of a `spanlab modes --json` result (its
/// record `structure.record`, default 0) become a modal structure: its channels the points,
/// each mode's frequency, damping ratio and real shape; `structure.modal_masses_kg` (one
/// value, or one per mode) scales the shapes (identified shapes carry no mass scaling).
fn import_modes(table: &mut toml::Table) -> std::result::Result<(), String> {
    let Some(toml::Value::Table(st)) = table.get_mut("structure") else {
        return Ok(());
    };
    let Some(from) = st.remove("modes_from") else {
        return Ok(());
    };
    let path = from
        .as_str()
        .ok_or("key `structure.modes_from`: give the path of a `spanlab modes --json` file")?
        .to_string();
    let index = match st.remove("record") {
        Some(v) => v
            .as_integer()
            .filter(|i| *i >= 0)
            .ok_or("key `structure.record`: give a record index >= 0")? as usize,
        None => 0,
    };
    let masses: Vec<f64> = match st.remove("modal_masses_kg") {
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .collect::<Option<_>>()
            .ok_or("key `structure.modal_masses_kg`: give numbers in kg")?,
        Some(v) => vec![
            v.as_float()
                .or(v.as_integer().map(|i| i as f64))
                .ok_or("key `structure.modal_masses_kg`: give a number in kg")?,
        ],
        None => {
            return Err(format!(
                "key `structure.modes_from = \"{path}\"`: identified shapes carry no mass scaling: \
                 give structure.modal_masses_kg (one value for every mode, or one per mode, in kg, \
                 for the shapes as identified: unit maximum)"
            ));
        }
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("key `structure.modes_from`: cannot read {path}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        format!("key `structure.modes_from`: {path} is not JSON ({e}): give a `spanlab modes --json` file")
    })?;
    let rec = v["records"].get(index).ok_or_else(|| {
        format!("key `structure.record = {index}`: {path} has no such record (see its \"records\")")
    })?;
    let points: Vec<toml::Value> = rec["channels"]
        .as_array()
        .ok_or(format!("{path}: record {index} has no \"channels\""))?
        .iter()
        .map(|c| toml::Value::String(c.as_str().unwrap_or_default().to_string()))
        .collect();
    let modes = rec["modes"]
        .as_array()
        .ok_or(format!("{path}: record {index} has no \"modes\""))?;
    if modes.is_empty() {
        return Err(format!(
            "key `structure.modes_from`: {path} record {index} found no modes"
        ));
    }
    if masses.len() != 1 && masses.len() != modes.len() {
        return Err(format!(
            "key `structure.modal_masses_kg`: {} values for {} modes: give one, or one per mode",
            masses.len(),
            modes.len()
        ));
    }
    let mut out = Vec::new();
    for (k, m) in modes.iter().enumerate() {
        let num = |key: &str| m[key].as_f64();
        let f = num("frequency_hz").ok_or(format!("{path}: mode {k} has no frequency_hz"))?;
        let z = num("damping_ratio").ok_or(format!(
            "{path}: mode {k} ({f:.3} Hz) has no damping estimate (FDD gives none): identify \
             with SSI or EFDD"
        ))?;
        let shape: Vec<toml::Value> = m["shape"]
            .as_array()
            .ok_or(format!("{path}: mode {k} has no shape"))?
            .iter()
            .map(|x| toml::Value::Float(x.as_f64().unwrap_or(f64::NAN)))
            .collect();
        let mut t = toml::Table::new();
        t.insert("frequency_hz".into(), toml::Value::Float(f));
        t.insert("damping_ratio".into(), toml::Value::Float(z));
        t.insert("shape".into(), toml::Value::Array(shape));
        t.insert(
            "modal_mass_kg".into(),
            toml::Value::Float(masses[if masses.len() == 1 { 0 } else { k }]),
        );
        out.push(toml::Value::Table(t));
    }
    st.insert("kind".into(), toml::Value::String("modal".into()));
    st.insert("points".into(), toml::Value::Array(points));
    st.insert("modes".into(), toml::Value::Array(out));
    Ok(())
}

/// Parses a `--set` value as TOML (number, boolean, array, quoted string), else as a bare string.
fn parse_value(raw: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// Applies one `key.path=value` override; list entries are addressed by index
/// (`tmds.0.position_m`). Setting a TMD's `frequency_hz` drops its `stiffness_n_per_m` and
/// vice versa, and an entry's `point` drops its `position_m` and vice versa, since exactly
/// one of each pair may be given.
pub fn apply_set(root: &mut toml::Value, spec: &str) -> Result<()> {
    let (path, raw) = spec
        .split_once('=')
        .ok_or_else(|| invalid("expected key.path=value, e.g. --set moving_mass.mass_kg=18"))?;
    let keys: Vec<&str> = path.trim().split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        bail!("empty key segment in `{path}`");
    }
    let value = parse_value(raw.trim());
    let mut cur: &mut toml::Value = root;
    for (i, key) in keys.iter().enumerate() {
        let last = i + 1 == keys.len();
        let so_far = keys[..=i].join(".");
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    if *key == "frequency_hz" {
                        t.remove("stiffness_n_per_m");
                    }
                    if *key == "stiffness_n_per_m" {
                        t.remove("frequency_hz");
                    }
                    if *key == "point" {
                        t.remove("position_m");
                    }
                    if *key == "position_m" {
                        t.remove("point");
                    }
                    t.insert(key.to_string(), value);
                    return Ok(());
                }
                t.entry(key.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = key.parse().map_err(|_| {
                    invalid(format!(
                        "`{so_far}`: this is a list, address an entry by its index (0, 1, ...)"
                    ))
                })?;
                let len = a.len();
                if idx >= len {
                    bail!("`{so_far}`: index {idx} is past the end of the list ({len} entries)");
                }
                if last {
                    a[idx] = value;
                    return Ok(());
                }
                &mut a[idx]
            }
            _ => bail!(
                "`{}` is a value, not a table: it has no field `{key}`",
                keys[..i].join(".")
            ),
        };
    }
    Ok(())
}

impl From<String> for WorkbenchError {
    fn from(s: String) -> Self {
        WorkbenchError::Invalid(s)
    }
}

/// Reads a TOML file of the workbench other than `workspace.toml` (a pipeline, a sweep or
/// a detection-set spec): errors name the file and what it is meant to be, and a parse
/// error carries the parser's location and `hint`.
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &Path, what: &str, hint: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        invalid(format!(
            "cannot read the {what} {}: {e}; check the path",
            path.display()
        ))
    })?;
    toml::from_str(&text).map_err(|e| {
        invalid(format!(
            "{}: {}{hint}",
            path.display(),
            e.to_string().trim_end()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> toml::Value {
        toml::Value::Table(toml::from_str(EMBEDDED_DEFAULTS).expect("parses"))
    }

    #[test]
    fn embedded_defaults_are_the_model_defaults() {
        let cfg = from_value(root()).expect("embedded parses");
        assert_eq!(cfg.scenario, Scenario::default());
        assert_eq!(cfg.solver, SolverOptions::default());
        assert_eq!(cfg.sensor, SensorModel::default());
        assert_eq!(cfg.analysis, AnalysisConfig::default());
        assert_eq!(cfg.identify, IdentifySettings::default());
        assert_eq!(cfg.modal, ModalSettings::default());
        assert_eq!(
            cfg.modal.options().expect("valid"),
            ModalOptions::default(),
            "the [modal] section restates the modal crate's defaults"
        );
        assert_eq!(cfg.visual, VisualSettings::default());
        assert_eq!(cfg.datasets, DatasetLocations::default());
        assert_eq!(cfg.output, OutputSettings::default());
    }

    #[test]
    fn setting_a_point_drops_the_position_and_back() {
        let cfg = with(&["tmds.0.point=\"L1\""]).expect("valid: L1 is a station");
        assert_eq!(cfg.scenario.tmds[0].position_m, None);
        assert_eq!(cfg.scenario.tmds[0].point.as_deref(), Some("L1"));
        let e = with(&["tmds.0.point=\"X\""]).expect_err("no such station");
        assert!(e.contains("tmds.0.point") && e.contains("L1, Q3"), "{e}");
    }

    #[test]
    fn bad_modal_settings_name_the_key() {
        for (set, key) in [
            ("modal.orders=\"2-60\"", "modal.orders"),
            ("modal.mac_tolerance=1.5", "modal.mac_tolerance"),
            ("modal.block_rows=0", "modal.block_rows"),
            ("modal.method=\"lscf\"", "modal.method"),
        ] {
            let e = with(&[set]).expect_err(set);
            assert!(e.contains(key), "{set}: {e}");
        }
    }

    #[test]
    fn set_overrides_nested_and_indexed_keys() {
        let mut v = root();
        apply_set(&mut v, "moving_mass.mass_kg=18").expect("set");
        apply_set(&mut v, "tmds.0.position_m=3.1").expect("set");
        apply_set(&mut v, "tmds.0.frequency_hz=10.0").expect("set");
        let cfg = from_value(v).expect("valid");
        assert_eq!(cfg.scenario.moving_mass.mass_kg, 18.0);
        assert_eq!(cfg.scenario.tmds[0].position_m, Some(3.1));
        assert_eq!(cfg.scenario.tmds[0].frequency_hz, Some(10.0));
        assert_eq!(cfg.scenario.tmds[0].stiffness_n_per_m, None);
    }

    #[test]
    fn a_tmd_given_by_frequency_alone_parses() {
        let cfg: WorkspaceConfig = toml::from_str(
            "[[tmds]]\nposition_m = 2.0\nmass_kg = 10.0\nfrequency_hz = 9.0\ndamping_ratio = 0.05\n",
        )
        .expect("parses");
        assert_eq!(cfg.scenario.tmds[0].stiffness_n_per_m, None);
        assert!(cfg.scenario.validate().is_ok());
    }

    #[test]
    fn set_rejects_bad_paths_with_a_reason() {
        let mut v = root();
        let e = apply_set(&mut v, "tmds.5.mass_kg=1").expect_err("past end");
        assert!(e.to_string().contains("past the end"), "{e}");
        let e = apply_set(&mut v, "beam.modes.x=1").expect_err("scalar");
        assert!(e.to_string().contains("not a table"), "{e}");
        let e = apply_set(&mut v, "nonsense").expect_err("no =");
        assert!(e.to_string().contains("key.path=value"), "{e}");
    }

    #[test]
    fn unknown_keys_are_named_at_any_depth() {
        let mut v = root();
        apply_set(&mut v, "beam.lenght_m=3").expect("set inserts");
        let e = from_value(v).expect_err("unknown key");
        assert!(e.contains("lenght_m") && e.contains("key `beam"), "{e}");
        let mut v = root();
        apply_set(&mut v, "beamm.length_m=3").expect("set inserts");
        assert!(
            from_value(v)
                .expect_err("unknown section")
                .contains("beamm")
        );
        let mut v = root();
        apply_set(&mut v, "sensor.noise=3").expect("set inserts");
        let e = from_value(v).expect_err("unknown workbench key");
        assert!(e.contains("noise") && e.contains("key `sensor"), "{e}");
    }

    fn with(sets: &[&str]) -> std::result::Result<WorkspaceConfig, String> {
        let mut v = root();
        for s in sets {
            apply_set(&mut v, s).expect("set");
        }
        let cfg = from_value(v)?;
        cfg.validate()?;
        Ok(cfg)
    }

    #[test]
    fn the_embedded_configuration_is_valid() {
        with(&[]).expect("valid");
    }

    #[test]
    fn wrong_types_name_the_key_and_the_unit_rule() {
        let e = with(&["beam.length_m=\"5.83 m\""]).expect_err("string");
        assert!(
            e.contains("key `beam.length_m`") && e.contains("_m metres"),
            "{e}"
        );
        let e = with(&["analysis.nonsense=1"]).expect_err("unknown");
        assert!(e.contains("nonsense"), "{e}");
    }

    #[test]
    fn a_time_step_too_coarse_for_the_modes_kept_is_refused() {
        // Mode 3 of the span is at 9 × 9.8 = 88 Hz, above the 64 Hz Nyquist of 1/128 s.
        let e = with(&["beam.modes=3"]).expect_err("too coarse");
        assert!(
            e.contains("time.dt_s") && e.contains("beam.modes = 3") && e.contains("88."),
            "{e}"
        );
        with(&["beam.modes=3", "time.dt_s=0.001953125"]).expect("fine");
    }

    #[test]
    fn the_sensor_rate_is_checked_only_where_the_sensor_is_used() {
        // 100 Hz does not divide 128 Hz: the configuration loads, the sensor refuses.
        let cfg = with(&["sensor.sample_rate_hz=100"]).expect("loads");
        let e = cfg.sensor_for_simulation().expect_err("not a divisor");
        assert!(e.to_string().contains("sensor.sample_rate_hz"), "{e}");
    }

    #[test]
    fn impossible_values_are_refused_with_the_range() {
        let e = with(&["tmds.0.mass_kg=-1"]).expect_err("negative mass");
        assert!(e.contains("mass_kg"), "{e}");
        let e = with(&["tmds.0.position_m=7"]).expect_err("outside");
        assert!(e.contains("position_m"), "{e}");
        let e = with(&["identify.band=[1.2, 2.0]"]).expect_err("band");
        assert!(e.contains("identify.band"), "{e}");
        let e = with(&["visual.shape_points=1"]).expect_err("points");
        assert!(e.contains("visual.shape_points"), "{e}");
        let e = with(&["sensor.range_g=0"]).expect_err("range");
        assert!(e.contains("sensor.range_g"), "{e}");
        let e = with(&["visual.animated_s=0"]).expect_err("animation");
        assert!(e.contains("visual.animated_s"), "{e}");
        let e = with(&["identify.f0_tolerance=0.9"]).expect_err("tolerance");
        assert!(e.contains("identify.f0_tolerance"), "{e}");
        let e = with(&["identify.natural_damping_ceiling=0"]).expect_err("ceiling");
        assert!(e.contains("identify.natural_damping_ceiling"), "{e}");
        let e = with(&["identify.relative_damping_ceiling=0.5"]).expect_err("relative");
        assert!(e.contains("identify.relative_damping_ceiling"), "{e}");
    }

    #[test]
    fn f0_is_auto_or_a_number_of_hz() {
        assert_eq!(with(&[]).expect("default").identify.f0_hz, F0Setting::Auto);
        assert!(with(&[]).expect("default").f0_prior().is_none());
        let cfg = with(&["identify.f0_hz=9.8"]).expect("number");
        assert_eq!(cfg.identify.f0_hz, F0Setting::Hz(9.8));
        assert_eq!(cfg.f0_prior().map(|p| p.f0_hz), Some(9.8));
        assert_eq!(
            with(&["identify.f0_hz=10"])
                .expect("integer")
                .identify
                .f0_hz,
            F0Setting::Hz(10.0)
        );
        assert_eq!(
            with(&["identify.f0_hz=\"auto\""])
                .expect("auto")
                .identify
                .f0_hz,
            F0Setting::Auto
        );
        let e = with(&["identify.f0_hz=\"blind\""]).expect_err("text");
        assert!(e.contains("identify.f0_hz") && e.contains("auto"), "{e}");
        let e = with(&["identify.f0_hz=-3"]).expect_err("negative");
        assert!(e.contains("identify.f0_hz"), "{e}");
    }
}
