//! Loading `workspace.toml`, applying `--set key.path=value` overrides, validating.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use spanlab_model::{Beam, MovingMass, Roughness, Scenario, SolverOptions, Station, TimeGrid, Tmd};

/// The defaults compiled into the binary: the repository's own `workspace.toml`.
pub const EMBEDDED_DEFAULTS: &str = include_str!("../../../workspace.toml");

/// The whole workbench configuration as it appears in `workspace.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceConfig {
    /// The beam.
    pub beam: Beam,
    /// TMDs.
    pub tmds: Vec<Tmd>,
    /// The moving mass.
    pub moving_mass: MovingMass,
    /// Roughness.
    pub roughness: Roughness,
    /// Time grid.
    pub time: TimeGrid,
    /// Stations.
    pub stations: Vec<Station>,
    /// Solver.
    pub solver: SolverOptions,
}

impl WorkspaceConfig {
    /// The model scenario part.
    pub fn scenario(&self) -> Scenario {
        Scenario {
            beam: self.beam.clone(),
            tmds: self.tmds.clone(),
            moving_mass: self.moving_mass.clone(),
            roughness: self.roughness.clone(),
            time: self.time.clone(),
            stations: self.stations.clone(),
        }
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

/// Loads the configuration: `--config PATH` (must exist), else `./workspace.toml`, else the
/// embedded defaults; then applies each `--set` and validates.
pub fn load(config: Option<&Path>, sets: &[String]) -> Result<(WorkspaceConfig, Source)> {
    let (text, source) = match config {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| {
                format!(
                    "cannot read the configuration file {} given with --config: check the path",
                    p.display()
                )
            })?,
            Source::File(p.to_path_buf()),
        ),
        None => {
            let local = Path::new("workspace.toml");
            if local.is_file() {
                (
                    std::fs::read_to_string(local)
                        .with_context(|| format!("cannot read {}", local.display()))?,
                    Source::File(local.to_path_buf()),
                )
            } else {
                (EMBEDDED_DEFAULTS.to_string(), Source::Embedded)
            }
        }
    };
    let table: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow!("{source}: not valid TOML: {}", e.to_string().trim_end()))?;
    let mut value = toml::Value::Table(table);
    for s in sets {
        apply_set(&mut value, s).with_context(|| format!("in --set {s}"))?;
    }
    let cfg: WorkspaceConfig = WorkspaceConfig::deserialize(value)
        .map_err(|e| anyhow!("{source}: {}", e.message().trim_end()))?;
    cfg.scenario()
        .validate()
        .map_err(|e| anyhow!("{source}: {e}"))?;
    Ok((cfg, source))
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
/// vice versa, since exactly one of them may be given.
pub fn apply_set(root: &mut toml::Value, spec: &str) -> Result<()> {
    let (path, raw) = spec
        .split_once('=')
        .ok_or_else(|| anyhow!("expected key.path=value, e.g. --set moving_mass.mass_kg=18"))?;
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
                    t.insert(key.to_string(), value);
                    return Ok(());
                }
                t.entry(key.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = key.parse().map_err(|_| {
                    anyhow!("`{so_far}`: this is a list, address an entry by its index (0, 1, ...)")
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_defaults_are_the_model_defaults() {
        let cfg: WorkspaceConfig = toml::from_str(EMBEDDED_DEFAULTS).expect("embedded parses");
        assert_eq!(cfg.scenario(), Scenario::default());
        assert_eq!(cfg.solver, SolverOptions::default());
    }

    fn root() -> toml::Value {
        toml::Value::Table(toml::from_str(EMBEDDED_DEFAULTS).expect("parses"))
    }

    #[test]
    fn set_overrides_nested_and_indexed_keys() {
        let mut v = root();
        apply_set(&mut v, "moving_mass.mass_kg=18").expect("set");
        apply_set(&mut v, "tmds.0.position_m=3.1").expect("set");
        apply_set(&mut v, "tmds.0.frequency_hz=10.0").expect("set");
        let cfg = WorkspaceConfig::deserialize(v).expect("valid");
        assert_eq!(cfg.moving_mass.mass_kg, 18.0);
        assert_eq!(cfg.tmds[0].position_m, 3.1);
        assert_eq!(cfg.tmds[0].frequency_hz, Some(10.0));
        assert_eq!(cfg.tmds[0].stiffness_n_per_m, None);
    }

    #[test]
    fn a_tmd_given_by_frequency_alone_parses() {
        let cfg: WorkspaceConfig = toml::from_str(
            "[[tmds]]\nposition_m = 2.0\nmass_kg = 10.0\nfrequency_hz = 9.0\ndamping_ratio = 0.05\n",
        )
        .expect("parses");
        assert_eq!(cfg.tmds[0].stiffness_n_per_m, None);
        assert!(cfg.scenario().validate().is_ok());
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
    fn unknown_keys_are_named() {
        let mut v = root();
        apply_set(&mut v, "beam.lenght_m=3").expect("set inserts");
        let e = WorkspaceConfig::deserialize(v).expect_err("unknown key");
        assert!(e.to_string().contains("lenght_m"), "{e}");
    }
}
