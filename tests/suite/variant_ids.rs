//! Variant ids are a dataset's identity: a resumed or merged run matches rows by them. These
//! ids were taken from the code before the key and model declarations were reorganised (issue
//! 11) and must never change: every shipped study at a handful of indices, and gearboxes with
//! several non-default models at once (whose hash order is the delicate part).

use std::path::Path;

use gearsweep::model::{DriverModel, LoadModel, MeshPhase, MeshShape, MeshStiffnessSource};
use gearsweep::model::{ParamKey, Preset, ToothedGear, TorqueProfile};
use gearsweep::study::{parse_study_with, Study, VariantId};

fn load(name: &str) -> Study {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
    parse_study_with(&text, &|p| {
        std::fs::read_to_string(dir.join(p)).map_err(|e| e.to_string())
    })
    .unwrap()
}

/// (study file, [(variant index, id)]). Two deliberate changes since they were taken (issue
/// 12): a grid's end points are now exactly the values given (shaft-stiffness's log-spaced
/// ends were 1 ulp off, so variants at an end have new ids), and a csv torque profile's id
/// follows its content, not only its name (torque-profiles variant 20).
const PINNED: &[(&str, &[(u64, &str)])] = &[
    (
        "bench-10k.toml",
        &[
            (0, "f887c9da1e388b9a"),
            (1, "07c31011fba903ae"),
            (3333, "ef20a5cb3348f0ca"),
            (5000, "a259331250654f2c"),
            (9999, "103ac772b017dbec"),
        ],
    ),
    (
        "helix-iso.toml",
        &[
            (0, "364cd6da4a65efea"),
            (1, "54c0344283198392"),
            (7, "9b255977d07dafb1"),
            (10, "a068fbe6648ee771"),
            (20, "9779863c3f1fc2f9"),
        ],
    ),
    (
        "lhs-stiffness.toml",
        &[
            (0, "840241d926c81c70"),
            (1, "58dbcd8498a387d6"),
            (333, "4a3c88763f8d2f64"),
            (500, "6a577e49c377e42c"),
            (999, "761014bf7b3eb772"),
        ],
    ),
    (
        "optimize-stiffness.toml",
        &[
            (0, "9634fd677ce1d42c"),
            (1, "d600173749b4638e"),
            (100, "d5a42ea64c2471bc"),
            (150, "51433b43c4f8cbc0"),
            (299, "5f1f30b442fdcdf4"),
        ],
    ),
    ("seed.toml", &[(0, "681c70665311cb28")]),
    (
        "shaft-stiffness.toml",
        &[
            (0, "68cc438d926b1088"),
            (1, "f879169d894437c8"),
            (833, "69474577f0c84ebe"),
            (1250, "43077205ab523a05"),
            (2499, "ac5d4a49ffcbad88"),
        ],
    ),
    (
        "teeth.toml",
        &[
            (0, "124818b10fae3f8c"),
            (1, "1fd584617411822d"),
            (21, "20ff0ad7576d89c2"),
            (31, "8306f2ac180256e4"),
            (62, "6b46bd19a8eb9222"),
        ],
    ),
    (
        "torque-profiles.toml",
        &[
            (0, "7de439d7a8ecdcb6"),
            (1, "8cd9449e795dfc76"),
            (7, "6aea3d9fe08aba0b"),
            (10, "247ae96edb0b6d08"),
            (20, "56b0b340a1d5c849"),
        ],
    ),
];

#[test]
fn shipped_studies_keep_their_variant_ids() {
    let mut wrong = Vec::new();
    for (file, pins) in PINNED {
        let study = load(file);
        for (index, id) in *pins {
            let got = study.variant(*index).id.to_string();
            if got != *id {
                wrong.push(format!("{file} variant {index}: {got}, pinned {id}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "variant ids changed:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn gearboxes_with_several_models_keep_their_ids() {
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::ContactLength;
    p.models.load = LoadModel::Fan;
    p.models.driver = DriverModel::InductionMotor;
    p.models.mesh_phase = MeshPhase::Rotation;
    p.models.mesh_stiffness = MeshStiffnessSource::Iso6336;
    p.set(ParamKey::FaceWidth(1), 0.01);
    p.set(ParamKey::FaceWidth(2), 0.012);
    p.set(ParamKey::HelixAngleDeg(1), 15.0);
    assert_eq!(VariantId::of(&p).to_string(), "a2c916b19c248297");

    let mut q = Preset::Seed.params();
    q.models.mesh_shape = MeshShape::Rectangular;
    q.models.driver = DriverModel::PrescribedSpeed;
    q.set(ParamKey::PitchErrorRms(ToothedGear::Gear1), 2e-6);
    q.set(ParamKey::ErrorSeed, 7.0);
    q.set(ParamKey::ToothFault(ToothedGear::Pinion2), 0.5);
    q.set(ParamKey::MeshDampingRatio(2), 0.05);
    q.set(ParamKey::ProfileShift(ToothedGear::Pinion1), 0.2);
    q.loading.load = TorqueProfile::Sinusoid {
        amplitude: 0.1,
        frequency_hz: 2.0,
        phase_rad: 0.0,
    };
    assert_eq!(VariantId::of(&q).to_string(), "99549c51df5e83a1");
}
