//! Our own textures, drawn in code as character art (crafter.md §12, option 1): 7 × 7 materials and
//! object sprites, 5 × 5 inventory icons and a 3 × 4 digit font. Colours follow the mean colours that
//! crafter.md §12 lists so that the images read like Crafter's; none of Crafter's assets are used.

use std::sync::OnceLock;

use super::rules::{Dir, ITEM_COUNT, Material};

/// Cell size in pixels (crafter.md §12: 64 // 9).
pub const UNIT: usize = 7;

type Rgb = [u8; 3];

/// A 7 × 7 RGB texture with a binary alpha mask (all opaque for materials).
#[derive(Clone)]
pub struct Sprite {
    /// Row-major RGB pixels.
    pub rgb: [[Rgb; UNIT]; UNIT],
    /// Opaque pixels.
    pub alpha: [[bool; UNIT]; UNIT],
}

/// A 5 × 5 icon with alpha.
#[derive(Clone)]
pub struct Icon {
    /// Row-major RGB pixels.
    pub rgb: [[Rgb; 5]; 5],
    /// Opaque pixels.
    pub alpha: [[bool; 5]; 5],
}

/// Object sprite ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SpriteId {
    /// Player facing left.
    PlayerLeft = 0,
    /// Player facing right.
    PlayerRight,
    /// Player facing up.
    PlayerUp,
    /// Player facing down.
    PlayerDown,
    /// Sleeping player.
    PlayerSleep,
    /// Cow.
    Cow,
    /// Zombie.
    Zombie,
    /// Skeleton.
    Skeleton,
    /// Arrow flying left.
    ArrowLeft,
    /// Arrow flying right.
    ArrowRight,
    /// Arrow flying up.
    ArrowUp,
    /// Arrow flying down.
    ArrowDown,
    /// Sapling.
    Plant,
    /// Ripe sapling.
    PlantRipe,
}

impl SpriteId {
    /// The player sprite for a facing.
    pub fn player(d: Dir) -> Self {
        match d {
            Dir::Left => SpriteId::PlayerLeft,
            Dir::Right => SpriteId::PlayerRight,
            Dir::Up => SpriteId::PlayerUp,
            Dir::Down => SpriteId::PlayerDown,
        }
    }

    /// The arrow sprite for a direction.
    pub fn arrow(d: Dir) -> Self {
        match d {
            Dir::Left => SpriteId::ArrowLeft,
            Dir::Right => SpriteId::ArrowRight,
            Dir::Up => SpriteId::ArrowUp,
            Dir::Down => SpriteId::ArrowDown,
        }
    }
}

/// All textures, built once.
pub struct Textures {
    /// Material textures by id (id 0 is the grey "outside" cell).
    pub materials: [Sprite; Material::COUNT],
    /// Object sprites by [`SpriteId`].
    pub objects: Vec<Sprite>,
    /// Inventory icons in item order.
    pub icons: Vec<Icon>,
    /// Digits 0..=9, 3 wide × 4 tall.
    pub digits: [[[bool; 3]; 4]; 10],
}

/// Palette: a character maps to a colour; '.' is transparent in sprites.
fn color(c: char, base: Rgb) -> Option<Rgb> {
    Some(match c {
        '.' => return None,
        'o' => base,
        'k' => [20, 20, 20],
        'w' => [235, 235, 235],
        'W' => [250, 250, 250],
        'g' => [21, 161, 10],
        'G' => [16, 120, 8],
        'l' => [60, 190, 40],
        't' => [36, 102, 19],
        'T' => [24, 72, 12],
        'n' => [110, 70, 30],
        'N' => [80, 50, 20],
        'b' => [40, 116, 196],
        'B' => [70, 150, 225],
        's' => [127, 127, 127],
        'S' => [100, 100, 100],
        'p' => [128, 108, 72],
        'P' => [108, 90, 58],
        'y' => [215, 200, 129],
        'Y' => [190, 175, 110],
        'L' => [248, 115, 10],
        'M' => [255, 200, 40],
        'c' => [40, 40, 40],
        'i' => [200, 150, 110],
        'd' => [200, 255, 255],
        'D' => [80, 220, 220],
        'r' => [210, 40, 40],
        'R' => [150, 20, 20],
        'f' => [255, 140, 0],
        'h' => [115, 137, 98],
        'H' => [70, 90, 60],
        'z' => [53, 95, 65],
        'Z' => [30, 60, 40],
        'e' => [123, 119, 112],
        'E' => [190, 186, 176],
        'u' => [118, 94, 81],
        'U' => [220, 210, 200],
        'a' => [194, 186, 170],
        'v' => [20, 30, 90],
        'V' => [60, 80, 160],
        'q' => [255, 220, 60],
        x => unreachable!("no colour for texture character {x:?}"),
    })
}

fn sprite(rows: [&str; UNIT], base: Rgb, under: Option<&Sprite>) -> Sprite {
    let mut s = Sprite {
        rgb: [[[0; 3]; UNIT]; UNIT],
        alpha: [[false; UNIT]; UNIT],
    };
    for (y, row) in rows.iter().enumerate() {
        for (x, ch) in row.chars().enumerate().take(UNIT) {
            match color(ch, base) {
                Some(c) => {
                    s.rgb[y][x] = c;
                    s.alpha[y][x] = true;
                }
                None => {
                    if let Some(u) = under {
                        s.rgb[y][x] = u.rgb[y][x];
                        s.alpha[y][x] = true;
                    }
                }
            }
        }
    }
    s
}

fn icon(rows: [&str; 5]) -> Icon {
    let mut s = Icon {
        rgb: [[[0; 3]; 5]; 5],
        alpha: [[false; 5]; 5],
    };
    for (y, row) in rows.iter().enumerate() {
        for (x, ch) in row.chars().enumerate().take(5) {
            if let Some(c) = color(ch, [0, 0, 0]) {
                s.rgb[y][x] = c;
                s.alpha[y][x] = true;
            }
        }
    }
    s
}

const FLAT: [&str; UNIT] = ["ooooooo"; UNIT];

fn build() -> Textures {
    let grass = sprite(
        [
            "ggggggg", "gGggggg", "ggggGgg", "ggggggg", "gggggGg", "gGggggg", "ggggggg",
        ],
        [0; 3],
        None,
    );
    let stone = sprite(
        [
            "sssssss", "sSsssss", "ssssSss", "sssssss", "sSsssSs", "sssssss", "sssSsss",
        ],
        [0; 3],
        None,
    );
    let ore = |c: char| {
        let a = format!("ss{c}ssss");
        let b = format!("s{c}{c}sss{c}");
        let d = format!("ssss{c}{c}s");
        let e = format!("s{c}ssss{c}");
        let rows: [String; UNIT] = [
            "sssssss".into(),
            a,
            b,
            "sssssss".into(),
            d,
            e,
            "sssssss".into(),
        ];
        let refs: [&str; UNIT] = std::array::from_fn(|i| rows[i].as_str());
        sprite(refs, [0; 3], None)
    };
    let materials: [Sprite; Material::COUNT] = [
        sprite(FLAT, [127, 127, 127], None), // outside the world (crafter.md §12: grey)
        sprite(
            [
                "bbbbbbb", "bBBbbbb", "bbbbbbb", "bbbbBBb", "bbbbbbb", "bBBbbbb", "bbbbbbb",
            ],
            [0; 3],
            None,
        ),
        grass.clone(),
        stone,
        sprite(
            [
                "ppppppp", "ppPpppp", "ppppppp", "pppppPp", "pPppppp", "ppppppp", "ppppPpp",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "yyyyyyy", "yyyYyyy", "yYyyyyy", "yyyyyYy", "yyyyyyy", "yyYyyyy", "yyyyyyy",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "gtttttg", "ttTtttt", "tttttTt", "tTttttt", "gtttttg", "ggnNngg", "ggnNngg",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "LLLLLLL", "LMMLLLL", "LLLLMLL", "LLLLLLL", "LLMMLLL", "LLLLLML", "LLLLLLL",
            ],
            [0; 3],
            None,
        ),
        ore('c'),
        ore('i'),
        ore('D'),
        sprite(
            [
                "NNNNNNN", "nnnnnnn", "nNnnnNn", "nnnnnnn", "Nn...nN", "Nn...nN", "N.....N",
            ],
            [0; 3],
            Some(&grass),
        ),
        sprite(
            [
                "SSSSSSS", "SsssssS", "SsSSSsS", "SSfffSS", "SSfMfSS", "SSSSSSS", "SSSSSSS",
            ],
            [0; 3],
            None,
        ),
    ];
    let objects = vec![
        sprite(
            [
                "..hhh..", ".hhhhh.", ".khhhh.", "..hhh..", ".HhhhH.", "..H.H..", "..H.H..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "..hhh..", ".hhhhh.", ".hhhhk.", "..hhh..", ".HhhhH.", "..H.H..", "..H.H..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "..HHH..", ".hhhhh.", ".hhhhh.", "..hhh..", ".HhhhH.", "..H.H..", "..H.H..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "..hhh..", ".hkhkh.", ".hhhhh.", "..hhh..", ".HhhhH.", "..H.H..", "..H.H..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", ".......", ".......", "VVvvvvv", "VVvvvvv", ".......", ".......",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", "uU...u.", "uUuUuuU", "uuUuuuu", ".u.u.u.", ".u...u.", ".......",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "..zzz..", ".zkzkz.", ".zzzzz.", "zzZZZzz", "z.zzz.z", "..Z.Z..", "..Z.Z..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "..EEE..", ".EkEkE.", "..EEE..", ".eEeEe.", "e.EEE.e", "..e.e..", "..e.e..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", ".......", ".......", "aaaaaaa", ".......", ".......", ".......",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", ".......", ".......", "aaaaaaa", ".......", ".......", ".......",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "...a...", "...a...", "...a...", "...a...", "...a...", "...a...", "...a...",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                "...a...", "...a...", "...a...", "...a...", "...a...", "...a...", "...a...",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", "...l...", "..lTl..", "...T...", ".lTTTl.", "...T...", "..TTT..",
            ],
            [0; 3],
            None,
        ),
        sprite(
            [
                ".......", "..rlr..", "..lTl..", ".r.T.r.", ".lTTTl.", "...T...", "..TTT..",
            ],
            [0; 3],
            None,
        ),
    ];
    // Arrow heads: one pixel darker at the front end so the direction is visible.
    let mut objects = objects;
    objects[SpriteId::ArrowLeft as usize].rgb[3][0] = [90, 80, 70];
    objects[SpriteId::ArrowRight as usize].rgb[3][6] = [90, 80, 70];
    objects[SpriteId::ArrowUp as usize].rgb[0][3] = [90, 80, 70];
    objects[SpriteId::ArrowDown as usize].rgb[6][3] = [90, 80, 70];
    let pick = |head: char| {
        [
            format!("{h}{h}{h}{h}.", h = head),
            "..nN.".to_string(),
            ".n.N.".into(),
            "n...N".into(),
            ".....".into(),
        ]
    };
    let sword = |blade: char| {
        [
            "....".to_string() + &blade.to_string(),
            format!("...{blade}."),
            format!("n{blade}..."),
            ".n...".into(),
            "n.n..".into(),
        ]
    };
    let as_icon = |rows: [String; 5]| icon(std::array::from_fn(|i| rows[i].as_str()));
    let icons: Vec<Icon> = vec![
        icon([".r.r.", "rrrrr", "rrrrr", ".rrr.", "..r.."]), // health
        icon(["..R..", ".rRr.", "rrrrr", ".rrr.", "..w.."]), // food
        icon(["..B..", ".BbB.", "BbbbB", "BbbbB", ".BBB."]), // drink
        icon(["...q.", "..q..", ".qqq.", "..q..", ".q..."]), // energy
        icon([".....", ".l.l.", "..T..", "..T..", ".TTT."]), // sapling
        icon([".....", "nnnnN", "nNnnN", "nnnnN", "....."]), // wood
        icon([".....", ".sss.", "sSsss", "sssSs", "....."]), // stone
        icon([".....", ".ccc.", "ckccc", "cccck", "....."]), // coal
        icon([".....", ".iii.", "iwiii", "iiiwi", "....."]), // iron
        icon(["..d..", ".dDd.", "dDdDd", ".dDd.", "..d.."]), // diamond
        as_icon(pick('n')),                                  // wood pickaxe
        as_icon(pick('s')),                                  // stone pickaxe
        as_icon(pick('i')),                                  // iron pickaxe
        as_icon(sword('n')),                                 // wood sword
        as_icon(sword('s')),                                 // stone sword
        as_icon(sword('i')),                                 // iron sword
    ];
    debug_assert_eq!(icons.len(), ITEM_COUNT);
    const FONT: [[&str; 4]; 10] = [
        ["###", "#.#", "#.#", "###"],
        [".#.", "##.", ".#.", "###"],
        ["##.", "..#", ".#.", "###"],
        ["###", ".##", "..#", "###"],
        ["#.#", "#.#", "###", "..#"],
        ["###", "##.", "..#", "##."],
        ["#..", "###", "#.#", "###"],
        ["###", "..#", ".#.", ".#."],
        ["###", "#.#", "###", "###"],
        ["###", "#.#", "###", "..#"],
    ];
    let digits = std::array::from_fn(|d| {
        std::array::from_fn(|y| {
            let row: Vec<char> = FONT[d][y].chars().collect();
            std::array::from_fn(|x| row[x] == '#')
        })
    });
    Textures {
        materials,
        objects,
        icons,
        digits,
    }
}

/// The textures, built on first use.
pub fn textures() -> &'static Textures {
    static T: OnceLock<Textures> = OnceLock::new();
    T.get_or_init(build)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_are_distinct() {
        let t = textures();
        assert_eq!(t.objects.len(), SpriteId::PlantRipe as usize + 1);
        assert_eq!(t.icons.len(), ITEM_COUNT);
        for i in 0..Material::COUNT {
            for j in 0..i {
                assert!(
                    t.materials[i].rgb != t.materials[j].rgb,
                    "materials {i} and {j} look alike"
                );
            }
        }
        for i in 0..t.objects.len() {
            for j in 0..i {
                let same = t.objects[i].rgb == t.objects[j].rgb
                    && t.objects[i].alpha == t.objects[j].alpha;
                assert!(!same, "sprites {i} and {j} look alike");
            }
        }
        for i in 0..t.icons.len() {
            for j in 0..i {
                assert!(
                    t.icons[i].rgb != t.icons[j].rgb,
                    "icons {i} and {j} look alike"
                );
            }
        }
        for i in 1..10 {
            for j in 1..i {
                assert_ne!(t.digits[i], t.digits[j], "digits {i} and {j} look alike");
            }
        }
    }
}
