fn main() {
    let wheel = std::env::args().nth(1).expect("wheel");
    let root = hra_envs::procgen::assets::cache_root().unwrap();
    let m = hra_envs::procgen::assets::import_wheel(std::path::Path::new(&wheel), &root).unwrap();
    println!("{} files into {}", m.files.len(), root.display());
}
