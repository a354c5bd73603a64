//! Procgen's own pictures: the PNGs of the pinned `procgen` wheel, imported once into a per-user
//! cache and decoded as Qt decodes them.
//!
//! The assets are not part of hra (they ship in the `procgen` wheel on PyPI under their authors'
//! licences, listed in [`ASSET_LICENSES`]); `hra env assets procgen [--wheel FILE]` imports them:
//!
//! 1. the wheel [`WHEEL_FILE`] is fetched with pip (or given), and its SHA-256 must be
//!    [`WHEEL_SHA256`];
//! 2. every `procgen/data/assets/**.png` is extracted into a temporary directory beside the cache
//!    entry, with `manifest.json` (procgen version, wheel hash, SHA-256 of every file) and
//!    `ASSET_LICENSES.md`; the directory is then renamed into place, so a crash leaves no
//!    half-written cache;
//! 3. [`ProcgenAssets::load`] checks the manifest and every file's hash before a command draws,
//!    and decodes each PNG on first use.
//!
//! Cache location: `$HRA_CACHE_DIR/procgen-0.10.7` when `HRA_CACHE_DIR` is set, else
//! `$XDG_CACHE_HOME/hra/procgen-0.10.7`, else `~/.cache/hra/procgen-0.10.7`.
//!
//! Pixels are premultiplied ARGB in one `u32` (`0xAARRGGBB`), as `QImage::Format_ARGB32_Premultiplied`
//! holds them after `load_resource_ptr`'s `convertToFormat` (`qPremultiply`'s rounding). Qt 5.13's
//! PNG reader applies no gamma (the reader's gamma is unset), so neither does this one.

use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use sha2::{Digest, Sha256};
use thiserror::Error;

/// The procgen release whose pictures hra draws (its game logic is the same release's).
pub const PROCGEN_VERSION: &str = "0.10.7";
/// The pinned wheel the assets come from.
pub const WHEEL_FILE: &str =
    "procgen-0.10.7-cp310-cp310-manylinux_2_17_x86_64.manylinux2014_x86_64.whl";
/// SHA-256 of [`WHEEL_FILE`].
pub const WHEEL_SHA256: &str = "4b594d14e42f0f2166e59a9e294477b906eb99c90c3343b570b7124cbc865f53";
/// Where the PNGs sit inside the wheel.
const WHEEL_ASSET_PREFIX: &str = "procgen/data/assets/";
/// How many PNGs the wheel carries.
pub const ASSET_COUNT: usize = 1288;
/// The environment variable that overrides the cache root.
pub const CACHE_ENV: &str = "HRA_CACHE_DIR";
/// Authors and licences of the assets (openai/procgen's `ASSET_LICENSES.md`), written next to
/// the imported files.
pub const ASSET_LICENSES: &str = include_str!("ASSET_LICENSES.md");
/// The command that imports the assets (named by every error that a missing cache causes).
pub const IMPORT_COMMAND: &str = "hra env assets procgen";

/// What can go wrong importing or loading the assets. Every message names the fix.
#[derive(Debug, Error)]
pub enum AssetError {
    /// No cache directory could be chosen.
    #[error("no cache directory: set HRA_CACHE_DIR (or HOME) and run `{IMPORT_COMMAND}`")]
    NoCacheDir,
    /// The assets were never imported.
    #[error(
        "procgen's assets are not imported (no {0}): run `{IMPORT_COMMAND}`, or use env.art = \"hra\""
    )]
    NotImported(PathBuf),
    /// A wheel with another hash (another version, or damaged).
    #[error(
        "{path}: SHA-256 {found} is not procgen {PROCGEN_VERSION}'s wheel ({WHEEL_SHA256}): pass {WHEEL_FILE} to `{IMPORT_COMMAND} --wheel`, or leave --wheel out to fetch it"
    )]
    WrongWheel {
        /// The wheel given.
        path: PathBuf,
        /// Its SHA-256.
        found: String,
    },
    /// The cache was imported from another procgen release.
    #[error(
        "{0}: the cache holds procgen {1}'s assets, not {PROCGEN_VERSION}'s: run `{IMPORT_COMMAND}` to re-import"
    )]
    OtherVersion(PathBuf, String),
    /// A file of the cache is missing or differs from the manifest.
    #[error("{0}: {1}: the asset cache is damaged; run `{IMPORT_COMMAND}` to re-import it")]
    Damaged(PathBuf, String),
    /// A PNG that does not decode.
    #[error("{0}: not a PNG procgen could load ({1}): run `{IMPORT_COMMAND}` to re-import")]
    BadPng(PathBuf, String),
    /// The wheel given cannot be read.
    #[error(
        "--wheel {0}: cannot read it ({1}): pass the downloaded {WHEEL_FILE}, or leave --wheel out to fetch it with pip"
    )]
    NoWheel(PathBuf, String),
    /// pip could not fetch the wheel.
    #[error("could not fetch {WHEEL_FILE} with pip ({0}): download it and pass it with --wheel")]
    Fetch(String),
    /// Reading or writing the cache failed.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    /// The wheel is not a zip archive with procgen's assets.
    #[error("{0}: {1}: pass procgen {PROCGEN_VERSION}'s wheel ({WHEEL_FILE})")]
    BadWheel(PathBuf, String),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> AssetError + '_ {
    move |e| AssetError::Io(path.to_path_buf(), e)
}

/// The cache root: `$HRA_CACHE_DIR`, else `$XDG_CACHE_HOME/hra`, else `$HOME/.cache/hra`.
pub fn cache_root() -> Result<PathBuf, AssetError> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if let Some(dir) = var(CACHE_ENV) {
        return Ok(dir);
    }
    if let Some(dir) = var("XDG_CACHE_HOME") {
        return Ok(dir.join("hra"));
    }
    var("HOME")
        .map(|h| h.join(".cache").join("hra"))
        .ok_or(AssetError::NoCacheDir)
}

/// The directory of this release's assets under `root`.
pub fn assets_dir(root: &Path) -> PathBuf {
    root.join(format!("procgen-{PROCGEN_VERSION}"))
}

/// `manifest.json` of an imported cache.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The procgen release the files come from.
    pub procgen_version: String,
    /// The wheel's file name.
    pub wheel: String,
    /// The wheel's SHA-256.
    pub wheel_sha256: String,
    /// SHA-256 of every PNG, by its path under `assets/` (procgen's names).
    pub files: BTreeMap<String, String>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Checks `wheel`'s hash and extracts its PNGs into [`assets_dir`]`(root)` (replacing what is
/// there); returns the manifest. Nothing is left half-extracted: the files go into a temporary
/// directory that is renamed into place at the end.
pub fn import_wheel(wheel: &Path, root: &Path) -> Result<Manifest, AssetError> {
    let bytes = std::fs::read(wheel)
        .map_err(|e| AssetError::NoWheel(wheel.to_path_buf(), e.to_string()))?;
    let found = sha256_hex(&bytes);
    if found != WHEEL_SHA256 {
        return Err(AssetError::WrongWheel {
            path: wheel.to_path_buf(),
            found,
        });
    }
    let bad = |m: String| AssetError::BadWheel(wheel.to_path_buf(), m);
    let mut zip =
        zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| bad(e.to_string()))?;
    std::fs::create_dir_all(root).map_err(io_err(root))?;
    let dest = assets_dir(root);
    // what an import killed half-way left behind (a partial or an old directory) goes first
    let stale = format!(".procgen-{PROCGEN_VERSION}.");
    for entry in std::fs::read_dir(root).map_err(io_err(root))?.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&stale) {
            let path = entry.path();
            std::fs::remove_dir_all(&path).map_err(io_err(&path))?;
        }
    }
    let tmp = root.join(format!(
        ".procgen-{PROCGEN_VERSION}.partial-{}",
        std::process::id()
    ));
    let result = (|| {
        let mut files = BTreeMap::new();
        for i in 0..zip.len() {
            let mut entry = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
            let name = entry.name().to_string();
            let Some(rel) = name.strip_prefix(WHEEL_ASSET_PREFIX) else {
                continue;
            };
            if !rel.ends_with(".png") {
                continue;
            }
            if rel
                .split('/')
                .any(|c| c.is_empty() || c == "." || c == "..")
            {
                return Err(bad(format!("unsafe path {name}")));
            }
            let mut data = Vec::with_capacity(entry.size() as usize);
            entry
                .read_to_end(&mut data)
                .map_err(|e| bad(format!("{name}: {e}")))?;
            let path = tmp.join("assets").join(rel);
            std::fs::create_dir_all(path.parent().expect("a file under assets/"))
                .map_err(io_err(&path))?;
            std::fs::write(&path, &data).map_err(io_err(&path))?;
            files.insert(rel.to_string(), sha256_hex(&data));
        }
        if files.len() != ASSET_COUNT {
            return Err(bad(format!(
                "{} PNG files under {WHEEL_ASSET_PREFIX}, expected {ASSET_COUNT}",
                files.len()
            )));
        }
        let manifest = Manifest {
            procgen_version: PROCGEN_VERSION.to_string(),
            wheel: WHEEL_FILE.to_string(),
            wheel_sha256: WHEEL_SHA256.to_string(),
            files,
        };
        let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises");
        let mpath = tmp.join("manifest.json");
        std::fs::write(&mpath, text).map_err(io_err(&mpath))?;
        let lpath = tmp.join("ASSET_LICENSES.md");
        std::fs::write(&lpath, ASSET_LICENSES).map_err(io_err(&lpath))?;
        Ok(manifest)
    })();
    let manifest = match result {
        Ok(m) => m,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    // Swap into place: the old cache (if any) moves aside first, then goes.
    let old = root.join(format!(
        ".procgen-{PROCGEN_VERSION}.old-{}",
        std::process::id()
    ));
    if dest.exists() {
        std::fs::rename(&dest, &old).map_err(io_err(&dest))?;
    }
    std::fs::rename(&tmp, &dest).map_err(io_err(&dest))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(io_err(&old))?;
    }
    Ok(manifest)
}

/// Fetches the pinned wheel into `dir` with pip (`pip download procgen==0.10.7 --no-deps
/// --only-binary=:all: --python-version 3.10 --platform manylinux_2_17_x86_64`); any Python's pip
/// works. Returns the wheel's path.
pub fn fetch_wheel(dir: &Path) -> Result<PathBuf, AssetError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let args = [
        "download",
        &format!("procgen=={PROCGEN_VERSION}"),
        "--no-deps",
        "--only-binary=:all:",
        "--python-version",
        "3.10",
        "--platform",
        "manylinux_2_17_x86_64",
        "--quiet",
        "-d",
    ];
    let mut tried = Vec::new();
    for (prog, pre) in [
        ("pip", &[][..]),
        ("pip3", &[][..]),
        ("python3", &["-m", "pip"][..]),
    ] {
        let out = std::process::Command::new(prog)
            .args(pre)
            .args(args)
            .arg(dir)
            .stdin(std::process::Stdio::null())
            .output();
        match out {
            Ok(o) if o.status.success() => {
                let path = dir.join(WHEEL_FILE);
                return if path.exists() {
                    Ok(path)
                } else {
                    Err(AssetError::Fetch(format!("pip left no {WHEEL_FILE}")))
                };
            }
            Ok(o) => {
                let err = String::from_utf8_lossy(&o.stderr);
                let last = err
                    .lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or("");
                tried.push(format!("{prog}: {}", last.trim()));
            }
            Err(e) => tried.push(format!("{prog}: {e}")),
        }
    }
    Err(AssetError::Fetch(tried.join("; ")))
}

/// A decoded picture: premultiplied ARGB pixels, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `0xAARRGGBB`, premultiplied (opaque images have `AA = FF`).
    pub pixels: Vec<u32>,
}

impl Image {
    /// The picture mirrored left to right (`QImage::mirrored(true, false)`).
    pub fn mirrored(&self) -> Self {
        let mut pixels = Vec::with_capacity(self.pixels.len());
        for row in self.pixels.chunks_exact(self.width) {
            pixels.extend(row.iter().rev());
        }
        Self {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// Qt's `qPremultiply` (its rounding of `c × a / 255`).
pub fn premultiply(r: u32, g: u32, b: u32, a: u32) -> u32 {
    let x = (r << 16) | (g << 8) | b;
    let mut t = (x & 0x00ff_00ff) * a;
    t = (t + ((t >> 8) & 0x00ff_00ff) + 0x0080_0080) >> 8;
    t &= 0x00ff_00ff;
    let mut y = ((x >> 8) & 0xff) * a;
    y = (y + ((y >> 8) & 0xff) + 0x80) & 0xff00;
    (a << 24) | y | t
}

/// Decodes a PNG as Qt's reader + `convertToFormat(ARGB32_Premultiplied)` do (palettes, grey and
/// 16-bit channels expanded to 8-bit RGBA first).
pub fn decode_png(bytes: &[u8]) -> Result<Image, String> {
    decode_png_as(bytes, true)
}

/// Decodes a PNG as `convertToFormat(Format_RGB32)` leaves it (backgrounds): the colour channels
/// as stored, alpha set opaque (`mask_alpha_converter`).
pub fn decode_png_opaque(bytes: &[u8]) -> Result<Image, String> {
    decode_png_as(bytes, false)
}

fn decode_png_as(bytes: &[u8], premultiplied: bool) -> Result<Image, String> {
    let pm = |r: u32, g: u32, b: u32, a: u32| {
        if premultiplied {
            premultiply(r, g, b, a)
        } else {
            0xff00_0000 | (r << 16) | (g << 8) | b
        }
    };
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "image too large".to_string())?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let (w, h) = (info.width as usize, info.height as usize);
    let data = &buf[..info.buffer_size()];
    let stride = info.line_size;
    let mut pixels = Vec::with_capacity(w * h);
    for row in data.chunks_exact(stride).take(h) {
        match info.color_type {
            png::ColorType::Rgba => {
                for p in row.chunks_exact(4).take(w) {
                    let [r, g, b, a] = [p[0], p[1], p[2], p[3]].map(u32::from);
                    pixels.push(pm(r, g, b, a));
                }
            }
            png::ColorType::Rgb => {
                for p in row.chunks_exact(3).take(w) {
                    let [r, g, b] = [p[0], p[1], p[2]].map(u32::from);
                    pixels.push(0xff00_0000 | (r << 16) | (g << 8) | b);
                }
            }
            png::ColorType::GrayscaleAlpha => {
                for p in row.chunks_exact(2).take(w) {
                    let (v, a) = (u32::from(p[0]), u32::from(p[1]));
                    pixels.push(pm(v, v, v, a));
                }
            }
            png::ColorType::Grayscale => {
                for &v in row.iter().take(w) {
                    let v = u32::from(v);
                    pixels.push(0xff00_0000 | (v << 16) | (v << 8) | v);
                }
            }
            png::ColorType::Indexed => return Err("palette left unexpanded".into()),
        }
    }
    if pixels.len() != w * h || w == 0 || h == 0 {
        return Err(format!("{w}x{h} image with {} pixels", pixels.len()));
    }
    Ok(Image {
        width: w,
        height: h,
        pixels,
    })
}

/// One picture of the store, decoded on first use, with its mirror image.
#[derive(Debug, Default)]
struct Slot {
    image: OnceLock<Result<Arc<Image>, String>>,
    mirrored: OnceLock<Arc<Image>>,
    opaque: OnceLock<Result<Arc<Image>, String>>,
}

/// The imported assets: checked against their manifest, decoded on first use, shared by every env
/// of a process (`Sync`).
#[derive(Debug)]
pub struct ProcgenAssets {
    dir: PathBuf,
    manifest_hash: String,
    index: HashMap<String, usize>,
    slots: Vec<Slot>,
}

impl ProcgenAssets {
    /// Loads the cache at [`assets_dir`]`(root)`: the manifest must be this release's and every
    /// file must be there with its recorded SHA-256.
    pub fn load(root: &Path) -> Result<Self, AssetError> {
        let dir = assets_dir(root);
        let mpath = dir.join("manifest.json");
        if !mpath.exists() {
            return Err(AssetError::NotImported(dir));
        }
        let text = std::fs::read(&mpath).map_err(io_err(&mpath))?;
        let manifest: Manifest = serde_json::from_slice(&text).map_err(|e| {
            AssetError::Damaged(mpath.clone(), format!("unreadable manifest ({e})"))
        })?;
        if manifest.procgen_version != PROCGEN_VERSION {
            return Err(AssetError::OtherVersion(mpath, manifest.procgen_version));
        }
        if manifest.wheel_sha256 != WHEEL_SHA256 || manifest.files.len() != ASSET_COUNT {
            return Err(AssetError::Damaged(
                mpath,
                format!(
                    "manifest lists {} files from wheel {}",
                    manifest.files.len(),
                    manifest.wheel_sha256
                ),
            ));
        }
        let mut index = HashMap::with_capacity(manifest.files.len());
        for (i, (rel, hash)) in manifest.files.iter().enumerate() {
            let path = dir.join("assets").join(rel);
            let bytes = std::fs::read(&path)
                .map_err(|e| AssetError::Damaged(path.clone(), format!("missing ({e})")))?;
            if &sha256_hex(&bytes) != hash {
                return Err(AssetError::Damaged(
                    path,
                    "altered (SHA-256 differs from manifest.json)".into(),
                ));
            }
            index.insert(rel.clone(), i);
        }
        let slots = (0..index.len()).map(|_| Slot::default()).collect();
        Ok(Self {
            dir,
            manifest_hash: sha256_hex(&text),
            index,
            slots,
        })
    }

    /// The store of the default cache ([`cache_root`]), loaded once per process.
    pub fn shared() -> Result<Arc<Self>, AssetError> {
        static SHARED: Mutex<Option<Arc<ProcgenAssets>>> = Mutex::new(None);
        let mut guard = SHARED.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(a) = guard.as_ref() {
            return Ok(Arc::clone(a));
        }
        let assets = Arc::new(Self::load(&cache_root()?)?);
        *guard = Some(Arc::clone(&assets));
        Ok(assets)
    }

    /// SHA-256 of the cache's `manifest.json` (what runs record as the assets used).
    pub fn manifest_hash(&self) -> &str {
        &self.manifest_hash
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn slot(&self, rel: &str) -> &Slot {
        let i = *self
            .index
            .get(rel)
            .unwrap_or_else(|| panic!("procgen asset {rel} is not in the wheel's manifest"));
        &self.slots[i]
    }

    /// The picture `rel` (procgen's path under `data/assets`), decoded on first use.
    ///
    /// # Panics
    /// If `rel` is not one of the wheel's files (a bug in a game's asset table) or no longer
    /// decodes (the cache was altered after [`ProcgenAssets::load`] checked it).
    pub fn image(&self, rel: &str) -> &Arc<Image> {
        self.decoded(rel, &self.slot(rel).image, decode_png)
    }

    /// The picture `rel` as a background (`Format_RGB32`: alpha dropped, see
    /// [`decode_png_opaque`]), decoded on first use. Panics as [`ProcgenAssets::image`].
    pub fn background(&self, rel: &str) -> &Arc<Image> {
        self.decoded(rel, &self.slot(rel).opaque, decode_png_opaque)
    }

    fn decoded<'s>(
        &self,
        rel: &str,
        cell: &'s OnceLock<Result<Arc<Image>, String>>,
        decode: fn(&[u8]) -> Result<Image, String>,
    ) -> &'s Arc<Image> {
        let decoded = cell.get_or_init(|| {
            let path = self.dir.join("assets").join(rel);
            std::fs::read(&path)
                .map_err(|e| e.to_string())
                .and_then(|b| decode(&b))
                .map(Arc::new)
        });
        match decoded {
            Ok(img) => img,
            Err(e) => panic!(
                "{}",
                AssetError::BadPng(self.dir.join("assets").join(rel), e.clone())
            ),
        }
    }

    /// [`ProcgenAssets::image`] mirrored left to right (`basic_reflections`).
    pub fn mirrored(&self, rel: &str) -> &Arc<Image> {
        let slot = self.slot(rel);
        slot.mirrored
            .get_or_init(|| Arc::new(self.image(rel).mirrored()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn premultiply_rounds_as_qt() {
        assert_eq!(premultiply(255, 255, 255, 255), 0xffff_ffff);
        assert_eq!(premultiply(255, 0, 0, 128), 0x8080_0000);
        assert_eq!(premultiply(10, 20, 30, 0), 0);
        // qPremultiply: (x*a + ((x*a)>>8) + 0x80) >> 8
        let c = 200u32 * 100;
        let want = (c + (c >> 8) + 0x80) >> 8;
        assert_eq!((premultiply(200, 200, 200, 100) >> 16) & 0xff, want);
    }

    #[test]
    fn mirrored_reverses_rows() {
        let img = Image {
            width: 2,
            height: 2,
            pixels: vec![1, 2, 3, 4],
        };
        assert_eq!(img.mirrored().pixels, vec![2, 1, 4, 3]);
    }
}
