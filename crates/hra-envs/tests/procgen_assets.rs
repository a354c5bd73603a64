//! The asset cache refuses what it cannot trust: an altered file, a missing file, another
//! procgen version's manifest. Works on a copy of the user's import (`hra env assets procgen`);
//! without one it fails under `CI=true` and otherwise skips, saying why.

use std::path::{Path, PathBuf};

use hra_envs::procgen::assets::{self, AssetError, ProcgenAssets};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let dest = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &dest);
        } else {
            std::fs::copy(entry.path(), dest).unwrap();
        }
    }
}

/// A fresh copy of the imported cache under a temporary root.
fn copied_cache(name: &str) -> Option<PathBuf> {
    let root = match assets::cache_root().and_then(|r| ProcgenAssets::load(&r).map(|_| r)) {
        Ok(r) => r,
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI must import procgen's assets first (`just procgen-assets`): {e}"
            );
            eprintln!("skipped: {e}");
            return None;
        }
    };
    let tmp = std::env::temp_dir().join(format!("hra-assets-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    copy_dir(&assets::assets_dir(&root), &assets::assets_dir(&tmp));
    Some(tmp)
}

#[test]
fn a_damaged_or_foreign_cache_is_refused_with_the_fix() {
    let Some(root) = copied_cache("damaged") else {
        return;
    };
    let loaded = ProcgenAssets::load(&root).expect("the copy loads");
    assert_eq!(loaded.manifest_hash().len(), 64);
    let img = loaded.image("misc_assets/iconCircle_white.png");
    assert_eq!((img.width, img.height), (17, 17));
    let dir = assets::assets_dir(&root);
    let file = dir.join("assets/kenney/Tiles/lava.png");

    // altered
    let original = std::fs::read(&file).unwrap();
    let mut changed = original.clone();
    changed.push(0);
    std::fs::write(&file, &changed).unwrap();
    let e = ProcgenAssets::load(&root).unwrap_err();
    assert!(matches!(e, AssetError::Damaged(..)), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("lava.png") && msg.contains("hra env assets procgen"),
        "{msg}"
    );

    // missing
    std::fs::remove_file(&file).unwrap();
    let e = ProcgenAssets::load(&root).unwrap_err();
    assert!(matches!(e, AssetError::Damaged(..)), "{e}");
    std::fs::write(&file, &original).unwrap();
    ProcgenAssets::load(&root).expect("restored");

    // another version's manifest
    let mpath = dir.join("manifest.json");
    let text = std::fs::read_to_string(&mpath).unwrap();
    std::fs::write(&mpath, text.replace("\"0.10.7\"", "\"0.10.4\"")).unwrap();
    let e = ProcgenAssets::load(&root).unwrap_err();
    assert!(matches!(e, AssetError::OtherVersion(..)), "{e}");
    assert!(e.to_string().contains("0.10.4"), "{e}");

    // no import at all
    std::fs::remove_dir_all(&dir).unwrap();
    let e = ProcgenAssets::load(&root).unwrap_err();
    assert!(matches!(e, AssetError::NotImported(..)), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}

/// A wheel whose hash is not the pinned one is refused before anything is written.
#[test]
fn a_wrong_wheel_leaves_no_cache() {
    let root = std::env::temp_dir().join(format!("hra-assets-{}-wrong", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let wheel = root.join(assets::WHEEL_FILE);
    std::fs::write(&wheel, b"PK\x03\x04 not procgen").unwrap();
    let e = assets::import_wheel(&wheel, &root).unwrap_err();
    assert!(matches!(e, AssetError::WrongWheel { .. }), "{e}");
    assert_eq!(
        std::fs::read_dir(&root).unwrap().count(),
        1,
        "only the wheel given is there"
    );
    assert!(!assets::assets_dir(&root).exists());
    let _ = std::fs::remove_dir_all(&root);
}

/// An import replaces what an earlier one left: a partial directory of an import killed
/// half-way and an older (here: damaged) cache. Needs the pinned wheel where
/// `hra env assets procgen` downloads it (`<cache>/downloads/`); CI fetches it first.
#[test]
fn an_import_replaces_leftovers_and_an_old_cache() {
    let wheel = match assets::cache_root() {
        Ok(r) => r.join("downloads").join(assets::WHEEL_FILE),
        Err(e) => panic!("{e}"),
    };
    if !wheel.exists() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI must fetch the wheel first (`just procgen-assets`): no {}",
            wheel.display()
        );
        eprintln!("skipped: no {}", wheel.display());
        return;
    }
    let root = std::env::temp_dir().join(format!("hra-assets-{}-reimport", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let partial = root.join(".procgen-0.10.7.partial-1");
    std::fs::create_dir_all(partial.join("assets")).unwrap();
    let old = assets::assets_dir(&root);
    std::fs::create_dir_all(&old).unwrap();
    std::fs::write(old.join("manifest.json"), b"{}").unwrap();
    assert!(ProcgenAssets::load(&root).is_err());
    let manifest = assets::import_wheel(&wheel, &root).unwrap();
    assert_eq!(manifest.files.len(), assets::ASSET_COUNT);
    assert!(!partial.exists());
    let names: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["procgen-0.10.7".to_string()]);
    ProcgenAssets::load(&root).expect("the new import loads");
    let _ = std::fs::remove_dir_all(&root);
}
