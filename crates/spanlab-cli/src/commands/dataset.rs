//! `spanlab dataset paper-reference`: the paper's Figure 4–7 cases simulated by spanlab.

use anyhow::{Result, anyhow};
use spanlab_data::features::Labels;
use spanlab_data::manifest::{Manifest, ManifestRecord, write_manifest};
use spanlab_data::sweep::{Case, measure};
use spanlab_data::table::{record_frame, write_table};
use spanlab_signal::SensorModel;

use super::Context;
use super::simulate::scenario_for;
use crate::args::{DatasetArgs, DatasetName, TmdChoice};

/// Runs the command.
pub fn run(ctx: &Context, a: &DatasetArgs) -> Result<()> {
    let DatasetName::PaperReference = a.name;
    // Figures 4-5: M = 27 kg, v = 0.33 m/s without and with the TMD; Figures 6-7: the
    // as-built TMD against Den Hartog's for M = 27 and 18 kg at v = 0.50 and 0.30 m/s.
    let mut cases = vec![
        (27.0, 0.33, TmdChoice::None),
        (27.0, 0.33, TmdChoice::Configured),
    ];
    for m in [27.0, 18.0] {
        for v in [0.50, 0.30] {
            cases.push((m, v, TmdChoice::Configured));
            cases.push((m, v, TmdChoice::DenHartog));
        }
    }
    std::fs::create_dir_all(&a.out)?;
    let mut records = Vec::new();
    for (i, (m, v, tmd)) in cases.into_iter().enumerate() {
        let mut s = scenario_for(ctx, tmd)?;
        s.moving_mass.mass_kg = m;
        s.moving_mass.speed_m_per_s = v;
        let label = match tmd {
            TmdChoice::None => "none",
            TmdChoice::Configured => "as-built",
            TmdChoice::DenHartog => "den-hartog",
        };
        let name = format!("m{m:.0}_v{:03.0}_{label}", v * 100.0);
        let t = s.tmds.first();
        let labels = Labels {
            tmd_present: Some(t.is_some()),
            mass_kg: Some(m),
            speed_m_per_s: Some(v),
            tmd_mass_kg: t.map(|t| t.mass_kg),
            tmd_frequency_hz: t.map(|t| t.omega_rad_per_s() / (2.0 * std::f64::consts::PI)),
            tmd_damping_ratio: t.map(|t| t.damping_ratio),
            roughness_rms_m: Some(s.roughness.rms_m),
        };
        let case = Case {
            index: i,
            scenario: s,
            labels: labels.clone(),
            noise_seed: 1000 + i as u64,
        };
        let rec = measure(&case, &SensorModel::default())?;
        let file = format!("{name}.parquet");
        let mut df = record_frame(&rec).map_err(|e| anyhow!("{e}"))?;
        write_table(&mut df, &a.out.join(&file))?;
        records.push(ManifestRecord {
            file: file.into(),
            channels: Vec::new(),
            labels,
        });
    }
    let manifest = Manifest {
        name: "paper-reference".into(),
        description: "The paper's Figure 4-7 cases (no TMD / as-built TMD at M = 27 kg, v = 0.33 m/s; \
                      as-built against Den Hartog for M = 27 and 18 kg at v = 0.50 and 0.30 m/s), \
                      simulated by spanlab with the default solver from workspace.toml and measured \
                      with the G-Link-200 sensor model (25 ug/sqrt(Hz), 20 bit over +-8 g, 128 Hz). \
                      Made by: spanlab dataset paper-reference --out datasets/paper-reference"
            .into(),
        records,
    };
    write_manifest(&manifest, &a.out.join("manifest.toml"))?;
    ctx.log.info(format!(
        "wrote {} records and manifest.toml to {}",
        manifest.records.len(),
        a.out.display()
    ));
    Ok(())
}
