//! World generation (crafter.md §10): materials from layered OpenSimplex noise, then the initial
//! cows, zombies and skeletons. Thresholds, sizes and rule order are Crafter's; uniform draws are
//! made only when the noise test before them passed.

use super::noise::OpenSimplex;
use super::rules::{AREA, CELLS, Material, START};
use super::world::{Object, ObjectKind, World};

/// `N(x, y, z, {size: weight})`: the weighted sum of `noise3(x / size, y / size, z)`, divided by
/// the weight sum when `normalize` (crafter.md §10).
#[inline]
fn layered(n: &OpenSimplex, x: f64, y: f64, z: f64, sizes: &[(f64, f64)], normalize: bool) -> f64 {
    let mut value = 0.0;
    let mut total = 0.0;
    for &(size, weight) in sizes {
        value += weight * n.noise3(x / size, y / size, z);
        total += weight;
    }
    if normalize { value / total } else { value }
}

#[inline]
fn single(n: &OpenSimplex, x: f64, y: f64, z: f64, size: f64) -> f64 {
    n.noise3(x / size, y / size, z)
}

/// Fills a world made by [`World::blank`] with Crafter's terrain and initial creatures, drawing
/// the noise seed and every uniform from the world's stream.
pub fn generate(world: &mut World) {
    let noise = OpenSimplex::new(i64::from(world.rng.below((1u32 << 31) - 1)));
    let mut tunnels = vec![false; CELLS];
    let (px, py) = (f64::from(START.0), f64::from(START.1));
    // Pass 1: materials, x outer, y inner.
    for x in 0..AREA {
        for y in 0..AREA {
            let (xf, yf) = (f64::from(x), f64::from(y));
            let dist = ((xf - px).powi(2) + (yf - py).powi(2)).sqrt();
            let start = 4.0 - dist + 2.0 * single(&noise, xf, yf, 8.0, 3.0);
            let start = 1.0 / (1.0 + (-start).exp());
            let material = if start > 0.5 {
                Material::Grass
            } else {
                let water = layered(&noise, xf, yf, 3.0, &[(15.0, 1.0), (5.0, 0.15)], false) + 0.1
                    - 2.0 * start;
                let mountain = layered(&noise, xf, yf, 0.0, &[(15.0, 1.0), (5.0, 0.3)], true)
                    - (4.0 * start + 0.3 * water);
                if mountain > 0.15 {
                    if single(&noise, xf, yf, 6.0, 7.0) > 0.15 && mountain > 0.3 {
                        Material::Path // cave
                    } else if single(&noise, 2.0 * xf, yf / 5.0, 7.0, 3.0) > 0.4 {
                        tunnels[(y * AREA + x) as usize] = true; // horizontal tunnel
                        Material::Path
                    } else if single(&noise, xf / 5.0, 2.0 * yf, 7.0, 3.0) > 0.4 {
                        tunnels[(y * AREA + x) as usize] = true; // vertical tunnel
                        Material::Path
                    } else if single(&noise, xf, yf, 1.0, 8.0) > 0.0 && world.rng.uniform() > 0.85 {
                        Material::Coal
                    } else if single(&noise, xf, yf, 2.0, 6.0) > 0.4 && world.rng.uniform() > 0.75 {
                        Material::Iron
                    } else if mountain > 0.18 && world.rng.uniform() > 0.994 {
                        Material::Diamond
                    } else if mountain > 0.3 && single(&noise, xf, yf, 6.0, 5.0) > 0.35 {
                        Material::Lava
                    } else {
                        Material::Stone
                    }
                } else if 0.25 < water && water <= 0.35 && single(&noise, xf, yf, 4.0, 9.0) > -0.2 {
                    Material::Sand
                } else if water > 0.3 {
                    Material::Water
                } else if single(&noise, xf, yf, 5.0, 7.0) > 0.0 && world.rng.uniform() > 0.8 {
                    Material::Tree
                } else {
                    Material::Grass
                }
            };
            if material != Material::Grass {
                world.set_material((x, y), material);
            }
        }
    }
    // Pass 2: objects on walkable cells (grass, sand, path); the first match wins.
    for x in 0..AREA {
        for y in 0..AREA {
            let m = world.material((x, y));
            if !m.creature_walkable() {
                continue;
            }
            let dist = (f64::from(x - START.0).powi(2) + f64::from(y - START.1).powi(2)).sqrt();
            let kind = if dist > 3.0 && m == Material::Grass && world.rng.uniform() > 0.985 {
                Some(ObjectKind::Cow)
            } else if dist > 10.0 && world.rng.uniform() > 0.993 {
                Some(ObjectKind::Zombie)
            } else if m == Material::Path
                && tunnels[(y * AREA + x) as usize]
                && world.rng.uniform() > 0.95
            {
                Some(ObjectKind::Skeleton)
            } else {
                None
            };
            if let Some(kind) = kind {
                world.add(Object::new(kind, (x, y)));
            }
        }
    }
}
