//! The amplitude spectrum, peak interpolation and labels on signals with known content.

use gearsweep::model::{CharacteristicFrequencies, ParamKey, Preset};
use gearsweep::spectrum::{find_peaks, label_peaks, LabelSet, SpectrumAnalyzer, WindowKind};

const FS: f64 = 20_000.0;
const NFFT: usize = 8192;

fn tone(freq: f64, amplitude: f64, phase: f64) -> impl Fn(usize) -> f64 {
    move |n| amplitude * (std::f64::consts::TAU * freq * n as f64 / FS + phase).cos()
}

fn sample(f: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..NFFT).map(f).collect()
}

#[test]
fn a_bin_centred_tone_returns_its_amplitude() {
    let df = FS / NFFT as f64;
    let freq = 180.0 * df;
    let x = sample(|n| 3.0 + tone(freq, 0.75, 0.4)(n));
    let mut a = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    let s = a.spectrum(&x, FS);
    assert!((s.resolution_hz() - 2.441_406_25).abs() < 1e-12);
    assert!(
        (s.amplitude[180] - 0.75).abs() < 1e-9,
        "{}",
        s.amplitude[180]
    );
    assert!(s.amplitude[0] < 1e-12, "mean removed: {}", s.amplitude[0]);
    // The Hann leakage stays within the neighbouring bins.
    assert!(s.amplitude[183] < 1e-12);
}

#[test]
fn an_off_bin_tone_is_recovered_within_one_percent() {
    let mut a = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    for (freq, amp) in [(437.333, 2.0), (262.4, 0.5), (1312.0, 1e-3)] {
        let x = sample(tone(freq, amp, 1.1));
        let s = a.spectrum(&x, FS);
        let peaks = find_peaks(&s, 1e-3, 5);
        let p = &peaks[0];
        assert!(
            (p.freq_hz - freq).abs() < 0.01 * s.resolution_hz(),
            "{} vs {freq}",
            p.freq_hz
        );
        assert!(
            (p.amplitude - amp).abs() < 0.01 * amp,
            "{} vs {amp}",
            p.amplitude
        );
        // Evaluated at the exact frequency the amplitude is exact, whatever the bin.
        let exact = a.amplitude_at(&x, FS, freq);
        assert!((exact - amp).abs() < 1e-6 * amp, "{exact} vs {amp}");
        // The raw bin shows the Hann scalloping loss, up to 15 %: why peaks are interpolated.
        assert!(s.amplitude[p.bin] < amp * 1.0001 && s.amplitude[p.bin] > 0.84 * amp);
    }
}

#[test]
fn two_tones_are_separated_and_ranked() {
    let x = sample(|n| tone(262.4, 1.0, 0.0)(n) + tone(524.8, 4.0, 0.3)(n));
    let mut a = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    let s = a.spectrum(&x, FS);
    let peaks = find_peaks(&s, 1e-3, 10);
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    assert!(
        (peaks[0].freq_hz - 524.8).abs() < 0.05 && (peaks[0].rel_amplitude - 1.0).abs() < 1e-12
    );
    assert!(
        (peaks[1].rel_amplitude - 0.25).abs() < 0.0025,
        "{}",
        peaks[1].rel_amplitude
    );
}

#[test]
fn peaks_get_gear_labels() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, 0.2);
    let cf = CharacteristicFrequencies::of(&p.validate().unwrap());
    let (fm1, fm2) = (cf.mesh_hz[0], cf.mesh_hz[1]);
    let x = sample(|n| {
        tone(fm1, 1.0, 0.0)(n)
            + tone(2.0 * fm2, 0.5, 0.0)(n)
            + tone(fm1 - fm2, 0.2, 0.0)(n)
            + tone(1000.0, 0.3, 0.0)(n)
    });
    let mut a = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    let s = a.spectrum(&x, FS);
    let mut peaks = find_peaks(&s, 1e-3, 10);
    let labels = LabelSet::new(&cf, &[], 5);
    label_peaks(&mut peaks, &labels, s.resolution_hz());
    let label_at = |f: f64| {
        peaks
            .iter()
            .find(|p| (p.freq_hz - f).abs() < 0.5)
            .and_then(|p| p.label.clone())
    };
    assert_eq!(label_at(fm1).as_deref(), Some("f_m1"));
    assert_eq!(label_at(2.0 * fm2).as_deref(), Some("2f_m2"));
    assert_eq!(label_at(fm1 - fm2).as_deref(), Some("f_m1-f_m2"));
    // 1000 Hz is no gear frequency of the seed: it stays unlabelled.
    assert_eq!(label_at(1000.0), None);
    // 3 f_m1 = 5 f_m2 exactly; the simpler name wins.
    assert_eq!(labels.nearest(3.0 * fm1, 1.0).unwrap().label, "3f_m1");
}

#[test]
fn presence_tells_a_weak_tone_from_a_strong_neighbours_leakage() {
    use gearsweep::spectrum::{leakage, presence};
    let df = FS / NFFT as f64;
    let strong = 400.3 * df;
    let weak = strong + 12.0 * df;
    // A strong tone, a weak real one 12 bins off (1e-3 of it), and a little broadband noise.
    let noise = |n: usize| 1e-6 * ((n as f64 * 12.9898).sin() * 43_758.545).fract();
    let x = sample(|n| tone(strong, 1.0, 0.2)(n) + tone(weak, 1e-3, 1.0)(n) + noise(n));
    let mut a = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    let s = a.spectrum(&x, FS);
    let peaks = find_peaks(&s, 1e-4, 10);
    let tones: Vec<(f64, f64)> = peaks.iter().map(|p| (p.freq_hz, p.amplitude)).collect();
    let judge = |f: f64| {
        let amp = a.amplitude_at(&x, FS, f);
        let leak = leakage(WindowKind::Hann, &tones, f, s.resolution_hz());
        (amp, presence(&s, f, amp, 10.0, leak))
    };
    // The weak tone is present.
    let (amp, p) = judge(weak);
    assert!((amp - 1e-3).abs() < 1e-5 && p.present, "{amp} {p:?}");
    // 2.24 bins from the strong tone the window alone shows ~0.024 of it: large, yet absent,
    // and the leakage estimate accounts for what is seen to a few per cent.
    let (amp, p) = judge(strong - 2.24 * df);
    assert!(amp > 0.02 && !p.present, "{amp} {p:?}");
    assert!(
        (p.leakage - amp).abs() < 0.05 * amp,
        "{} vs {amp}",
        p.leakage
    );
    // Far from both, at the noise: absent, the floor near the noise level.
    let (amp, p) = judge(strong + 200.0 * df);
    assert!(!p.present && p.floor < 1e-5, "{amp} {p:?}");
}

#[test]
fn a_weak_line_beside_a_strong_one_gets_its_own_amplitude() {
    // A mesh tone of amplitude 1 at an off-bin frequency, a runout sideband 1e-4 of it
    // 13.667 Hz (5.6 bins) above, an absent sideband below, and an offset: the windowed
    // transform at the sidebands is mostly the tone's leakage, the fit is each line's own.
    let (fm, fr) = (437.333, 13.667);
    let freqs = [fm, fm + fr, fm - fr];
    let signal: Vec<f64> = (0..NFFT)
        .map(|i| {
            let t = i as f64 / FS;
            0.3 + (std::f64::consts::TAU * fm * t + 0.4).cos()
                + 1e-4 * (std::f64::consts::TAU * (fm + fr) * t - 1.1).cos()
        })
        .collect();
    for kind in [WindowKind::Hann, WindowKind::Rectangular] {
        let analyzer = SpectrumAnalyzer::new(NFFT, kind);
        let lines = analyzer.line_amplitudes(&signal, FS, &freqs);
        let [tone, upper, lower] = [lines.fitted[0], lines.fitted[1], lines.fitted[2]];
        assert!((tone - 1.0).abs() < 1e-9, "{kind:?}: tone {tone}");
        assert!((upper - 1e-4).abs() < 1e-10, "{kind:?}: sideband {upper}");
        assert!(lower < 1e-10, "{kind:?}: absent sideband {lower}");
        // The windowed values are not the lines': the tone's leakage dominates them.
        let (w_upper, w_lower) = (lines.windowed[1], lines.windowed[2]);
        assert!(
            (w_upper - 1e-4).abs() > 1e-5,
            "{kind:?}: windowed {w_upper}"
        );
        assert!(w_lower > 1e-5, "{kind:?}: windowed absent line {w_lower}");
        // A lone line's windowed amplitude is its own, as before.
        let alone = analyzer.amplitudes_at(&signal, FS, &[fm]);
        assert!((alone[0] - lines.windowed[0]).abs() < 1e-15);
    }
}

#[test]
fn lines_the_window_cannot_separate_are_unresolved_and_one_line_named_twice_is_shared() {
    // A tone at f, and lines asked for at f (twice: one frequency under two names), at
    // f + 7 bins and f + 7.9 bins with a weaker tone at the first (inside Hann's main lobe of
    // each other: the stronger carries the pair's fit, the other is unresolved, NaN), at
    // f + 13 bins (resolved: nothing there) and within a bin of 0 Hz (NaN).
    let bin = FS / NFFT as f64;
    let f = 1000.0;
    let tone = |freq: f64, i: usize| (std::f64::consts::TAU * freq * i as f64 / FS).cos();
    let signal: Vec<f64> = (0..NFFT)
        .map(|i| tone(f, i) + 0.1 * tone(f + 7.0 * bin, i))
        .collect();
    let analyzer = SpectrumAnalyzer::new(NFFT, WindowKind::Hann);
    let asked = [
        f,
        f,
        f + 7.0 * bin,
        f + 7.9 * bin,
        f + 13.0 * bin,
        0.9 * bin,
    ];
    let lines = analyzer.line_amplitudes(&signal, FS, &asked);
    assert!((lines.fitted[0] - 1.0).abs() < 1e-9, "{}", lines.fitted[0]);
    assert_eq!(lines.fitted[0], lines.fitted[1]);
    assert!((lines.fitted[2] - 0.1).abs() < 1e-9, "{:?}", lines.fitted);
    assert!(lines.fitted[3].is_nan(), "{:?}", lines.fitted);
    assert!(lines.fitted[4] < 1e-9, "{}", lines.fitted[4]);
    assert!(lines.fitted[5].is_nan());
    // The rectangle's reach is half a bin: 0.9 bins apart is resolved there.
    let rect = SpectrumAnalyzer::new(NFFT, WindowKind::Rectangular);
    let lines = rect.line_amplitudes(&signal, FS, &asked);
    assert!(
        (lines.fitted[2] - 0.1).abs() < 1e-9 && lines.fitted[3] < 1e-9,
        "{:?}",
        lines.fitted
    );
}
