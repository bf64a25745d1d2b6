//! The `[quantizer]` table: kinds, defaults, validation and `build`.

use crate::common;

use geokeep_model::error::{Checked, Validate};
use geokeep_quantizers::{build, QuantizerConfig, QuantizerKind};

#[test]
fn kinds_parse_and_serialise_by_name() {
    for (name, kind) in [
        ("continuous", QuantizerKind::Continuous),
        ("pwm", QuantizerKind::Pwm),
        ("sigma-delta", QuantizerKind::SigmaDelta),
        ("milp-exact", QuantizerKind::MilpExact),
    ] {
        assert_eq!(QuantizerKind::parse(name).unwrap(), kind);
        assert_eq!(kind.to_string(), name);
        let c: QuantizerConfig = toml::from_str(&format!("kind = \"{name}\"")).unwrap();
        assert_eq!(c.kind, kind);
    }
    let e = QuantizerKind::parse("bang-bang").unwrap_err().to_string();
    assert!(
        e.contains("quantizer.kind") && e.contains("bang-bang"),
        "{e}"
    );
    assert!(toml::from_str::<QuantizerConfig>("kind = \"sigma_delta\"").is_err());
    assert!(toml::from_str::<QuantizerConfig>("knd = \"pwm\"").is_err());
    // An unknown kind lists the registered ones.
    let e = toml::from_str::<QuantizerConfig>("kind = \"dither\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains(&QuantizerKind::known()), "{e}");
    assert_eq!(
        QuantizerKind::known(),
        "continuous, pwm, sigma-delta, milp-exact"
    );
    for kind in QuantizerKind::ALL {
        assert!(!kind.help().is_empty());
    }
}

#[test]
fn default_is_the_paper_and_build_names_match() {
    let c = QuantizerConfig::default();
    assert_eq!(c.kind, QuantizerKind::Pwm);
    assert_eq!(c.pwm.pulses_per_period, 5);
    c.validate("quantizer").unwrap();
    let g = common::geometry();
    for kind in QuantizerKind::ALL {
        let cfg = QuantizerConfig { kind, ..c.clone() };
        let q = build(Checked::new_ref(&cfg, "quantizer").unwrap(), &g).unwrap();
        assert_eq!(q.name(), kind.as_str());
    }
    let c: QuantizerConfig = toml::from_str(
        "kind = \"sigma-delta\"\n[sigma_delta]\nmin_on_time_s = 30.0\n[milp_exact]\nslots = 6",
    )
    .unwrap();
    assert_eq!(c.sigma_delta.min_on_time_s, 30.0);
    assert_eq!(c.milp_exact.slots, 6);
    let mut bad = QuantizerConfig::default();
    bad.pwm.pulses_per_period = 0;
    let e = Checked::new_ref(&bad, "quantizer").unwrap_err().to_string();
    assert!(e.contains("quantizer.pwm.pulses_per_period"), "{e}");
}
