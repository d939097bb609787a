//! `mitigate presets`: the presets, the hand models and the parameter paths.

use mitigate::params::Params;
use mitigate::presets::{self, PRESETS};

pub fn list_presets(paths: bool) {
    println!("presets:");
    let width = PRESETS.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in PRESETS {
        println!("  {:<width$} {}", p.name, p.description);
    }
    println!("hand models (the article's spring hands: grip x/y/z Hz, Table 3):");
    for (n, x, y, z) in presets::TABLE3 {
        println!("  {n:<12} {x}/{y}/{z}");
    }
    let [(g0, g1), (p0, p1), (f0, f1)] = presets::PERSON_BOUNDS;
    println!(
        "people (the KIT hand-arm with mass; `simulate --operator GRIP,PUSH[,FACTOR]`, `Person(…)` in a study, `mitigate hands`):"
    );
    println!("  grip force {g0}–{g1} N, push force {p0}–{p1} N, subject factor {f0:.2}–{f1:.2}");
    if paths {
        println!("parameter paths (default, appendix preset):");
        let p = Params::default();
        for path in Params::paths() {
            let v = p
                .get(&path)
                .ok()
                .flatten()
                .map(mitigate::study::format::shortest)
                .unwrap_or_else(|| "none".into());
            println!("  {path} = {v}");
        }
    }
}
