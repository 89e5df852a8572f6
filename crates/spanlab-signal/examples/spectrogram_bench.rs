//! Times the paper-window spectrogram (Hann, 128 samples, 120 overlap, 128 Hz) of samples read
//! from a file of little-endian f64, best of R runs: `spectrogram_bench FILE R`. Prints the
//! seconds and a checksum; `benches/spectrogram_vs_scipy.py` drives it against scipy.

use spanlab_signal::{Length, SpectrogramConfig, Stft};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: spectrogram_bench FILE [REPEATS]")?;
    let repeats: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(5);
    let bytes = std::fs::read(&path)?;
    let x: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let cfg = SpectrogramConfig {
        segment: Length::Samples(128),
        overlap: Length::Samples(120),
        ..SpectrogramConfig::default()
    };
    let mut stft = Stft::new(&cfg, 128.0)?;
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    for _ in 0..repeats {
        let t0 = std::time::Instant::now();
        let s = stft.spectrogram(&x)?;
        best = best.min(t0.elapsed().as_secs_f64());
        checksum = s.psd.iter().sum::<f64>();
    }
    println!("{best:.6} {checksum:.12e}");
    Ok(())
}
