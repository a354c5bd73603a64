//! One environment step (crafter.md §4): the player's update (§5, §6), the creatures (§7),
//! balancing (§8) and daylight (§9), as methods on [`World`].

use super::rules::{
    Achievement, Action, BALANCE, BALANCE_PERIOD, BARE_HAND_DAMAGE, Balanced, COW_FOOD, Dir,
    ITEM_MAX, Item, MAKE, Material, PLACE, PLANT_FOOD, PlaceResult, SWORD_DAMAGE, UPDATE_RADIUS,
    collect_rule, creature, daylight, life,
};
use super::world::{CHUNK_COUNT, Object, ObjectKind, World, chunk_bounds, chunk_of, l1};

/// `sign` of an integer as −1, 0 or 1.
#[inline]
fn sign(v: i32) -> i32 {
    v.signum()
}

/// The step toward `target` from `from` (crafter.md §7): along x if |dx| > |dy| (long axis) or
/// |dx| <= |dy| (short axis), else along y; may be (0, 0).
#[inline]
pub fn toward(from: (i32, i32), target: (i32, i32), long_axis: bool) -> (i32, i32) {
    let (dx, dy) = (target.0 - from.0, target.1 - from.1);
    let use_x = if long_axis {
        dx.abs() > dy.abs()
    } else {
        dx.abs() <= dy.abs()
    };
    if use_x { (sign(dx), 0) } else { (0, sign(dy)) }
}

impl World {
    /// Advances the world by one step with the player's `action` (crafter.md §4 items 1–4).
    pub fn step(&mut self, action: Action) {
        self.compact();
        // 1. Step counter and daylight.
        self.step += 1;
        self.daylight = daylight(self.step);
        // 3. Objects in the snapshot, creation order, within L1 < 18 of the player (at that moment).
        let snapshot = self.slot_count();
        for slot in 0..snapshot {
            let Some(obj) = self.object(slot) else {
                continue;
            };
            if l1(obj.pos, self.player_pos()) >= UPDATE_RADIUS {
                continue;
            }
            match obj.kind {
                ObjectKind::Player => self.update_player(action),
                ObjectKind::Cow => self.update_cow(slot),
                ObjectKind::Zombie => self.update_zombie(slot),
                ObjectKind::Skeleton => self.update_skeleton(slot),
                ObjectKind::Arrow => self.update_arrow(slot),
                ObjectKind::Plant => self.update_plant(slot),
            }
        }
        // 4. Balancing every 10 steps.
        if self.step.is_multiple_of(BALANCE_PERIOD) {
            self.balance();
        }
    }

    // ----- the player (crafter.md §5) -----

    fn update_player(&mut self, chosen: Action) {
        let pos = self.player_pos();
        let facing = self.player_facing().delta();
        // 1. Target in front, computed before the action.
        let target = (pos.0 + facing.0, pos.1 + facing.1);
        // 2. Sleep handling.
        let mut action = chosen;
        if self.player.sleeping {
            if self.player.get(Item::Energy) < ITEM_MAX {
                action = Action::Sleep;
            } else {
                self.player.sleeping = false;
                self.player.achieve(Achievement::WakeUp);
            }
        }
        // 3. The action.
        match action {
            Action::Noop => {}
            Action::MoveLeft => self.player_move(Dir::Left),
            Action::MoveRight => self.player_move(Dir::Right),
            Action::MoveUp => self.player_move(Dir::Up),
            Action::MoveDown => self.player_move(Dir::Down),
            Action::Do => match self.object_at(target) {
                Some(slot) => self.player_do_object(slot),
                None => self.player_do_material(target),
            },
            Action::Sleep => {
                if self.player.get(Item::Energy) < ITEM_MAX {
                    self.player.sleeping = true;
                }
            }
            Action::PlaceStone | Action::PlaceTable | Action::PlaceFurnace | Action::PlacePlant => {
                self.player_place(action, target)
            }
            Action::MakeWoodPickaxe
            | Action::MakeStonePickaxe
            | Action::MakeIronPickaxe
            | Action::MakeWoodSword
            | Action::MakeStoneSword
            | Action::MakeIronSword => self.player_make(action, pos),
        }
        // 4.–5. Life statistics, then regeneration or degeneration (crafter.md §6).
        self.update_life_stats();
        self.regen_or_degen();
        // 6. Clamp the inventory to [0, 9].
        for v in self.player.inventory.iter_mut() {
            *v = (*v).clamp(0, ITEM_MAX);
        }
        // 7. Wake when hurt.
        let health = self.player.health();
        if health < self.player.last_health {
            self.player.sleeping = false;
        }
        self.player.last_health = health;
    }

    fn player_move(&mut self, dir: Dir) {
        // Facing changes even if the move is blocked (crafter.md §5).
        self.set_player_facing(dir);
        self.try_move(0, dir.delta(), Material::player_walkable);
        if self.material(self.player_pos()) == Material::Lava {
            self.player.set_health(0);
        }
    }

    fn damage(&self) -> i32 {
        SWORD_DAMAGE
            .iter()
            .find(|(sword, _)| self.player.get(*sword) > 0)
            .map_or(BARE_HAND_DAMAGE, |&(_, d)| d)
    }

    fn player_do_object(&mut self, slot: usize) {
        let damage = self.damage();
        let Some(obj) = self.object_mut(slot) else {
            return;
        };
        match obj.kind {
            ObjectKind::Zombie => {
                obj.health -= damage;
                if obj.health <= 0 {
                    self.player.achieve(Achievement::DefeatZombie);
                }
            }
            ObjectKind::Skeleton => {
                obj.health -= damage;
                if obj.health <= 0 {
                    self.player.achieve(Achievement::DefeatSkeleton);
                }
            }
            ObjectKind::Cow => {
                obj.health -= damage;
                if obj.health <= 0 {
                    *self.player.get_mut(Item::Food) += COW_FOOD;
                    self.player.hunger = 0.0;
                    self.player.achieve(Achievement::EatCow);
                }
            }
            ObjectKind::Plant => {
                if obj.ripe() {
                    obj.counter = 0;
                    *self.player.get_mut(Item::Food) += PLANT_FOOD;
                    self.player.achieve(Achievement::EatPlant);
                }
            }
            ObjectKind::Arrow | ObjectKind::Player => {}
        }
    }

    fn player_do_material(&mut self, target: (i32, i32)) {
        let material = self.material(target);
        if material == Material::Water {
            self.player.thirst = 0.0;
        }
        let Some(rule) = collect_rule(material) else {
            return;
        };
        if let Some(tool) = rule.requires
            && self.player.get(tool) < 1
        {
            return;
        }
        // The cell changes first, then one draw decides (crafter.md §5).
        self.set_material(target, rule.leaves);
        if rule.probability < 1.0 && self.rng.uniform() >= rule.probability {
            return;
        }
        *self.player.get_mut(rule.receive) += 1;
        self.player.achieve(rule.achievement);
    }

    fn player_place(&mut self, action: Action, target: (i32, i32)) {
        let Some(rule) = PLACE.iter().find(|r| r.action == action) else {
            return;
        };
        if self.object_at(target).is_some() {
            return;
        }
        if !rule.targets.contains(&self.material(target)) {
            return;
        }
        let (item, amount) = rule.consumes;
        if self.player.get(item) < amount {
            return;
        }
        *self.player.get_mut(item) -= amount;
        match rule.result {
            PlaceResult::Material(m) => self.set_material(target, m),
            PlaceResult::Plant => {
                self.add(Object::new(ObjectKind::Plant, target));
            }
        }
        self.player.achieve(rule.achievement);
    }

    /// Materials in the 3 × 3 block around `pos` (crafter.md §2). Python's slice with a negative
    /// start sees nothing, so on row or column 0 the block is empty.
    fn nearby_has(&self, pos: (i32, i32), m: Material) -> bool {
        if pos.0 < 1 || pos.1 < 1 {
            return false;
        }
        (-1..=1).any(|dx| (-1..=1).any(|dy| self.material((pos.0 + dx, pos.1 + dy)) == m))
    }

    fn player_make(&mut self, action: Action, pos: (i32, i32)) {
        let Some(rule) = MAKE.iter().find(|r| r.action == action) else {
            return;
        };
        if !rule.nearby.iter().all(|&m| self.nearby_has(pos, m)) {
            return;
        }
        if rule
            .consumes
            .iter()
            .any(|&(item, n)| self.player.get(item) < n)
        {
            return;
        }
        for &(item, n) in rule.consumes {
            *self.player.get_mut(item) -= n;
        }
        *self.player.get_mut(rule.gives) += 1;
        self.player.achieve(rule.achievement);
    }

    /// Hunger, thirst and fatigue (crafter.md §6); `sleeping` is the flag after this step's action.
    fn update_life_stats(&mut self) {
        let p = &mut self.player;
        let sleeping = p.sleeping;
        p.hunger += if sleeping {
            life::HUNGER_ASLEEP
        } else {
            life::HUNGER_AWAKE
        };
        if p.hunger > life::HUNGER_LIMIT {
            p.hunger = 0.0;
            p.inventory[Item::Food as usize] -= 1;
        }
        p.thirst += if sleeping {
            life::THIRST_ASLEEP
        } else {
            life::THIRST_AWAKE
        };
        if p.thirst > life::THIRST_LIMIT {
            p.thirst = 0.0;
            p.inventory[Item::Drink as usize] -= 1;
        }
        if sleeping {
            p.fatigue = (p.fatigue - 1.0).min(0.0);
        } else {
            p.fatigue += life::FATIGUE_AWAKE;
        }
        if p.fatigue < life::FATIGUE_REST_LIMIT {
            p.fatigue = 0.0;
            p.inventory[Item::Energy as usize] += 1;
        }
        if p.fatigue > life::FATIGUE_LIMIT {
            p.fatigue = 0.0;
            p.inventory[Item::Energy as usize] -= 1;
        }
    }

    /// Health regeneration or degeneration through the `recover` counter (crafter.md §6).
    fn regen_or_degen(&mut self) {
        let p = &mut self.player;
        let sleeping = p.sleeping;
        let needs_met = p.get(Item::Food) > 0
            && p.get(Item::Drink) > 0
            && (p.get(Item::Energy) > 0 || sleeping);
        if needs_met {
            p.recover += if sleeping {
                life::RECOVER_MET_ASLEEP
            } else {
                life::RECOVER_MET_AWAKE
            };
        } else {
            p.recover -= if sleeping {
                life::RECOVER_UNMET_ASLEEP
            } else {
                life::RECOVER_UNMET_AWAKE
            };
        }
        if p.recover > life::RECOVER_LIMIT {
            p.recover = 0.0;
            p.inventory[Item::Health as usize] += 1;
        }
        if p.recover < life::DEGEN_LIMIT {
            p.recover = 0.0;
            p.inventory[Item::Health as usize] -= 1;
        }
    }

    // ----- creatures (crafter.md §7) -----

    fn random_dir(&mut self) -> (i32, i32) {
        Dir::ALL[self.rng.below(4) as usize].delta()
    }

    /// Removes a creature whose health is ≤ 0; the caller's update then goes on (crafter.md §3).
    fn remove_if_dead(&mut self, slot: usize) {
        if self.object(slot).is_some_and(|o| o.health <= 0) {
            self.remove(slot);
        }
    }

    fn update_cow(&mut self, slot: usize) {
        self.remove_if_dead(slot);
        if self.rng.chance(creature::COW_MOVE_PROB) {
            let d = self.random_dir();
            self.try_move(slot, d, Material::creature_walkable);
        }
    }

    fn update_zombie(&mut self, slot: usize) {
        // Copies taken before a possible self-removal: a dying zombie still attacks (§3 quirk).
        let Some((mut pos, cooldown)) = self.object(slot).map(|o| (o.pos, o.counter)) else {
            return;
        };
        self.remove_if_dead(slot);
        let player = self.player_pos();
        if l1(pos, player) <= creature::ZOMBIE_CHASE_DIST
            && self.rng.chance(creature::ZOMBIE_CHASE_PROB)
        {
            let long = self.rng.chance(creature::ZOMBIE_LONG_AXIS_PROB);
            let d = toward(pos, player, long);
            self.try_move(slot, d, Material::creature_walkable);
        } else {
            let d = self.random_dir();
            self.try_move(slot, d, Material::creature_walkable);
        }
        if let Some(o) = self.object(slot) {
            pos = o.pos;
        }
        if l1(pos, player) <= 1 {
            let sleeping = self.player.sleeping;
            if cooldown > 0 {
                if let Some(o) = self.object_mut(slot) {
                    o.counter -= 1;
                }
            } else {
                let damage = if sleeping {
                    creature::ZOMBIE_SLEEP_DAMAGE
                } else {
                    creature::ZOMBIE_DAMAGE
                };
                let h = self.player.health();
                self.player.set_health(h - damage);
                if let Some(o) = self.object_mut(slot) {
                    o.counter = creature::ZOMBIE_COOLDOWN;
                }
            }
        }
    }

    fn update_skeleton(&mut self, slot: usize) {
        let Some(obj) = self.object(slot) else { return };
        let (pos, reload) = (obj.pos, obj.counter);
        self.remove_if_dead(slot);
        let reload = reload.saturating_sub(1);
        if let Some(o) = self.object_mut(slot) {
            o.counter = reload;
        }
        let player = self.player_pos();
        let d = l1(pos, player);
        if d <= creature::SKELETON_RETREAT_DIST {
            let long = self.rng.chance(creature::SKELETON_LONG_AXIS_PROB);
            let t = toward(pos, player, long);
            if self.try_move(slot, (-t.0, -t.1), Material::creature_walkable) {
                return;
            }
        }
        if d <= creature::SKELETON_SHOOT_DIST && self.rng.chance(creature::SKELETON_SHOOT_PROB) {
            let t = toward(pos, player, true);
            let target = (pos.0 + t.0, pos.1 + t.1);
            if reload == 0 && t != (0, 0) && self.is_free(target, Material::arrow_passable) {
                let mut arrow = Object::new(ObjectKind::Arrow, target);
                arrow.facing = Dir::from_delta(t).unwrap_or(Dir::Down);
                self.add(arrow);
                if let Some(o) = self.object_mut(slot) {
                    o.counter = creature::SKELETON_RELOAD;
                }
            }
        } else if d <= creature::SKELETON_APPROACH_DIST
            && self.rng.chance(creature::SKELETON_APPROACH_PROB)
        {
            let long = self.rng.chance(creature::SKELETON_LONG_AXIS_PROB);
            let t = toward(pos, player, long);
            self.try_move(slot, t, Material::creature_walkable);
        } else if self.rng.chance(creature::SKELETON_WANDER_PROB) {
            let t = self.random_dir();
            self.try_move(slot, t, Material::creature_walkable);
        }
    }

    fn update_arrow(&mut self, slot: usize) {
        let Some(obj) = self.object(slot) else { return };
        let d = obj.facing.delta();
        let target = (obj.pos.0 + d.0, obj.pos.1 + d.1);
        if let Some(hit) = self.object_at(target) {
            if hit == 0 {
                let h = self.player.health();
                self.player.set_health(h - creature::ARROW_DAMAGE);
            } else if let Some(o) = self.object_mut(hit) {
                o.health -= creature::ARROW_DAMAGE;
            }
            self.remove(slot);
            return;
        }
        let m = self.material(target);
        if !m.arrow_passable() {
            self.remove(slot);
            if matches!(m, Material::Table | Material::Furnace) {
                self.set_material(target, Material::Path);
            }
            return;
        }
        self.try_move(slot, d, Material::arrow_passable);
    }

    fn update_plant(&mut self, slot: usize) {
        let Some(obj) = self.object_mut(slot) else {
            return;
        };
        obj.counter += 1;
        let pos = obj.pos;
        let eaten = Dir::ALL.iter().any(|dir| {
            let d = dir.delta();
            self.object_at((pos.0 + d.0, pos.1 + d.1))
                .and_then(|s| self.object(s))
                .is_some_and(|o| {
                    matches!(
                        o.kind,
                        ObjectKind::Zombie | ObjectKind::Skeleton | ObjectKind::Cow
                    )
                })
        });
        if eaten && let Some(o) = self.object_mut(slot) {
            o.health -= 1;
        }
        self.remove_if_dead(slot);
    }

    // ----- balancing (crafter.md §8) -----

    fn balance(&mut self) {
        // Creature counts per chunk, by one pass over the objects.
        let mut counts = [[0u32; 3]; CHUNK_COUNT];
        for (_, o) in self.objects() {
            if let Some(k) = balanced_index(o.kind) {
                counts[chunk_of(o.pos)][k] += 1;
            }
        }
        let order: Vec<u8> = self.registered_chunks().to_vec();
        for &c in &order {
            for (k, rule) in BALANCE.iter().enumerate() {
                self.balance_object(c as usize, k, rule, counts[c as usize][k]);
            }
        }
    }

    fn balance_object(&mut self, c: usize, k: usize, rule: &super::rules::BalanceRule, n: u32) {
        let space = self.chunk_material_count(c, rule.material);
        let (tmin, tmax) = rule.targets(space, self.daylight);
        let n = n as i32;
        if n < tmin && self.rng.chance(rule.spawn_prob) {
            // One uniformly random cell of the spawn material in the chunk; no retry.
            let (x0, x1, y0, y1) = chunk_bounds(c);
            let mut pick = self.rng.below(space);
            let mut at = None;
            'scan: for x in x0..x1 {
                for y in y0..y1 {
                    if self.material((x, y)) == rule.material {
                        if pick == 0 {
                            at = Some((x, y));
                            break 'scan;
                        }
                        pick -= 1;
                    }
                }
            }
            let Some(pos) = at else { return };
            if self.object_at(pos).is_none() && l1(pos, self.player_pos()) >= rule.spawn_dist {
                self.add(Object::new(balanced_kind(rule.creature), pos));
            }
        } else if n > tmax && self.rng.chance(rule.despawn_prob) {
            let kind = balanced_kind(rule.creature);
            let members: Vec<(usize, (i32, i32))> = self
                .objects()
                .filter(|(_, o)| o.kind == kind && chunk_of(o.pos) == c)
                .map(|(s, o)| (s, o.pos))
                .collect();
            debug_assert_eq!(
                members.len() as i32,
                n,
                "chunk counts are stale for kind {k}"
            );
            if members.is_empty() {
                return;
            }
            let (slot, pos) = members[self.rng.below(members.len() as u32) as usize];
            if l1(pos, self.player_pos()) >= rule.despawn_dist {
                self.remove(slot);
            }
        }
    }
}

fn balanced_index(kind: ObjectKind) -> Option<usize> {
    match kind {
        ObjectKind::Zombie => Some(0),
        ObjectKind::Skeleton => Some(1),
        ObjectKind::Cow => Some(2),
        _ => None,
    }
}

fn balanced_kind(b: Balanced) -> ObjectKind {
    match b {
        Balanced::Zombie => ObjectKind::Zombie,
        Balanced::Skeleton => ObjectKind::Skeleton,
        Balanced::Cow => ObjectKind::Cow,
    }
}
