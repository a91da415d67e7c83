//! Compliant contacts between the body's contact spheres and the terrain (the floor, chair
//! seats, stair treads), computed here rather than by rapier's rigid contact solver.
//!
//! Normal force: Hunt & Crossley (1975), `F_n = k δ^{3/2} (1 + (3/2) c δ̇)`, the form OpenSim's
//! `HuntCrossleyForce` uses for foot–ground contact; `δ` is the sphere's penetration and `δ̇`
//! its rate. The heel pad's stiffness `k` is chosen so that one body weight (≈ 700 N) compresses
//! it by ≈ 8 mm, the magnitude of in-vivo heel-pad deformation in walking (Gefen et al. 2001,
//! *Clin. Biomech.* 16:921; Aerts et al. 1995, *J. Biomech.* 28:1299 measured its energy
//! dissipation). Unlike a rigid contact it spreads the heel strike over tens of milliseconds
//! instead of a one-tick impulse, so the force rises through the loading response as it does
//! under a person's heel.
//!
//! Tangential force: Coulomb friction with a stiff "bristle" spring–damper below the friction
//! limit (Haessig & Friedland 1991's bristle model), so a standing foot sticks instead of
//! creeping, and slips at `μ F_n`.
//!
//! Everything is in the sagittal plane: points are `(x, z)`, x forward, z up.

/// An axis-aligned box in the world's sagittal plane: a chair seat or a stair step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// Centre, m (x forward, z up).
    pub center: [f32; 2],
    /// Half extents, m (x, z).
    pub half: [f32; 2],
}

/// What the body can touch: the floor (z = 0 everywhere) and a few blocks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Terrain {
    /// Chair seats and stair steps.
    pub blocks: Vec<Block>,
}

/// A penetration: depth, m, and the outward unit normal of the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penetration {
    /// How deep the sphere is in, m (> 0).
    pub depth: f32,
    /// Outward normal of the surface at the contact, unit.
    pub normal: [f32; 2],
}

impl Terrain {
    /// The deepest penetration of a sphere of radius `r` centred at `c`, if it touches
    /// anything. Stair blocks overlap (each reaches the top of its step from the floor), so the
    /// deepest surface, not the sum, is the one that pushes.
    pub fn probe(&self, c: [f32; 2], r: f32) -> Option<Penetration> {
        let mut best = (c[1] < r).then_some(Penetration {
            depth: r - c[1],
            normal: [0.0, 1.0],
        });
        for b in &self.blocks {
            let Some(p) = block_probe(b, c, r) else {
                continue;
            };
            if best.is_none_or(|q| p.depth > q.depth) {
                best = Some(p);
            }
        }
        best
    }

    /// Height of the highest surface under `x` (the floor is 0), m.
    pub fn height_at(&self, x: f32) -> f32 {
        self.blocks
            .iter()
            .filter(|b| (x - b.center[0]).abs() <= b.half[0])
            .map(|b| b.center[1] + b.half[1])
            .fold(0.0, f32::max)
    }
}

fn block_probe(b: &Block, c: [f32; 2], r: f32) -> Option<Penetration> {
    let d = [c[0] - b.center[0], c[1] - b.center[1]];
    let q = [
        d[0].clamp(-b.half[0], b.half[0]),
        d[1].clamp(-b.half[1], b.half[1]),
    ];
    let n = [d[0] - q[0], d[1] - q[1]];
    let dist = (n[0] * n[0] + n[1] * n[1]).sqrt();
    if dist > 1e-6 {
        return (dist < r).then(|| Penetration {
            depth: r - dist,
            normal: [n[0] / dist, n[1] / dist],
        });
    }
    // The centre is inside the block: push out through the nearest face.
    let gaps = [
        (b.half[0] - d[0], [1.0, 0.0]),
        (b.half[0] + d[0], [-1.0, 0.0]),
        (b.half[1] - d[1], [0.0, 1.0]),
        (b.half[1] + d[1], [0.0, -1.0]),
    ];
    let (gap, normal) = gaps
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((0.0, [0.0, 1.0]));
    Some(Penetration {
        depth: r + gap,
        normal,
    })
}

/// Material of one kind of contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMaterial {
    /// Hunt–Crossley stiffness k, N/m^1.5.
    pub stiffness: f32,
    /// Hunt–Crossley dissipation c, s/m.
    pub dissipation: f32,
    /// Coulomb friction coefficient μ.
    pub friction: f32,
    /// Bristle stiffness below the friction limit, N/m.
    pub bristle_stiffness: f32,
    /// Bristle damping, N s/m.
    pub bristle_damping: f32,
}

impl ContactMaterial {
    /// A shod foot's heel pad or forefoot on a hard floor: one body weight (700 N) compresses it
    /// by 8 mm (`k = 700 / 0.008^1.5`); μ = 0.8 (rubber sole on a dry floor). c = 0.5 s/m: the
    /// heel pad's hysteresis, ≈ 30–33 % of the energy lost per loading cycle under
    /// locomotion-like loading (Ker 1996, *J. Exp. Biol.* 199:1501), is a restitution e ≈ 0.82,
    /// and a Hunt–Crossley contact has `c = 3 (1 − e) / (2 v)`: 0.54 s/m at a 0.5 m/s strike.
    /// It also keeps the explicit contact stable at the forefoot (see the test
    /// `the_forefoot_settles_under_two_body_weights_at_the_body_step`); c = 1 s/m was not.
    pub const FOOT: ContactMaterial = ContactMaterial {
        stiffness: 978_000.0,
        dissipation: 0.5,
        friction: 0.8,
        bristle_stiffness: 50_000.0,
        bristle_damping: 300.0,
    };

    /// Buttocks and thighs on a firm seat: 300 N compresses it by ≈ 13 mm.
    pub const SEAT: ContactMaterial = ContactMaterial {
        stiffness: 200_000.0,
        dissipation: 2.0,
        friction: 0.6,
        bristle_stiffness: 20_000.0,
        bristle_damping: 400.0,
    };

    /// The compression under a static normal force `force` N, m (`(F / k)^(2/3)`).
    pub fn compression(&self, force: f32) -> f32 {
        (force.max(0.0) / self.stiffness).powf(2.0 / 3.0)
    }
}

/// The tangential spring's state of one site: where it is anchored while it sticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bristle {
    anchor: Option<[f32; 2]>,
}

/// The force of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Normal force, N (≥ 0).
    pub normal: f32,
    /// Tangential force along `(n_z, −n_x)`, N.
    pub tangential: f32,
    /// Where it acts (the sphere's deepest point), m.
    pub point: [f32; 2],
    /// The force vector on the body, N.
    pub force: [f32; 2],
}

/// The contact force on a sphere at `c` (radius `r`) moving at `v` (m/s, the velocity of the
/// body at the contact point), updating its bristle. Zero when it touches nothing.
pub fn contact_force(
    m: &ContactMaterial,
    terrain: &Terrain,
    c: [f32; 2],
    v: [f32; 2],
    r: f32,
    bristle: &mut Bristle,
) -> ContactForce {
    let Some(p) = terrain.probe(c, r) else {
        bristle.anchor = None;
        return ContactForce::default();
    };
    let n = p.normal;
    let t = [n[1], -n[0]];
    let point = [c[0] - n[0] * (r - p.depth), c[1] - n[1] * (r - p.depth)];
    let rate = -(v[0] * n[0] + v[1] * n[1]);
    let normal =
        (m.stiffness * p.depth * p.depth.sqrt() * (1.0 + 1.5 * m.dissipation * rate)).max(0.0);
    let vt = v[0] * t[0] + v[1] * t[1];
    let anchor = *bristle.anchor.get_or_insert(point);
    let stretch = (point[0] - anchor[0]) * t[0] + (point[1] - anchor[1]) * t[1];
    let mut tangential = -m.bristle_stiffness * stretch - m.bristle_damping * vt;
    let limit = m.friction * normal;
    if tangential.abs() > limit {
        tangential = tangential.clamp(-limit, limit);
        // Slip: the anchor follows so that the spring alone would give the limit force.
        let s = -(tangential + m.bristle_damping * vt) / m.bristle_stiffness;
        bristle.anchor = Some([point[0] - t[0] * s, point[1] - t[1] * s]);
    }
    ContactForce {
        normal,
        tangential,
        point,
        force: [
            n[0] * normal + t[0] * tangential,
            n[1] * normal + t[1] * tangential,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_body_weight_compresses_the_heel_pad_by_8_mm() {
        let m = ContactMaterial::FOOT;
        let f = |depth: f32| m.stiffness * depth.powf(1.5);
        assert!((f(0.008) - 700.0).abs() < 5.0, "{}", f(0.008));
    }

    /// The forefoot at push-off: two body weights (1500 N) on the forefoot's effective mass
    /// (the foot's ankle inertia over the 0.14 m lever squared, 0.65–1 kg), integrated as the
    /// body step does (the force of the state at the end of a step acts during the next,
    /// semi-implicit Euler at 1 ms). The explicit damping `1.5 c F` must stay below `2 m / dt`:
    /// with c = 1 s/m it does not (2250 > 1600 N s/m at 0.8 kg), and the sphere chatters on
    /// and off the floor, as the walk's push-off did; with the foot's c it settles.
    #[test]
    fn the_forefoot_settles_under_two_body_weights_at_the_body_step() {
        let m = ContactMaterial::FOOT;
        let floor = Terrain::default();
        let (press, r, dt) = (1500.0f32, 0.02f32, 1e-3f32);
        for mass in [0.65f32, 0.8, 1.0] {
            let mut bristle = Bristle::default();
            let (mut z, mut v) = (r, 0.0f32);
            let mut force = 0.0f32;
            let mut lost = 0;
            for step in 0..400 {
                let dv = (force - press) / mass * dt;
                v += dv;
                z += v * dt;
                force = contact_force(&m, &floor, [0.0, z], [0.0, v], r, &mut bristle).normal;
                if step > 50 && force == 0.0 {
                    lost += 1;
                }
            }
            assert_eq!(lost, 0, "{mass} kg: {lost} steps off the floor");
            assert!(
                (force - press).abs() < 0.02 * press,
                "{mass} kg: {force} N at the end, pressed with {press}"
            );
        }
    }

    #[test]
    fn the_deepest_surface_pushes_on_overlapping_steps() {
        let t = Terrain {
            blocks: vec![
                Block {
                    center: [1.0, 0.15],
                    half: [0.5, 0.15],
                },
                Block {
                    center: [1.2, 0.3],
                    half: [0.3, 0.3],
                },
            ],
        };
        let p = t.probe([1.1, 0.61], 0.02).unwrap();
        assert!(
            (p.depth - 0.01).abs() < 1e-5 && p.normal == [0.0, 1.0],
            "{p:?}"
        );
        assert_eq!(t.height_at(1.1), 0.6);
        assert!(t.probe([3.0, 0.5], 0.02).is_none());
    }

    #[test]
    fn a_loaded_standing_sphere_sticks_and_a_pushed_one_slides() {
        let m = ContactMaterial::FOOT;
        let t = Terrain::default();
        let mut b = Bristle::default();
        let c = [0.0, 0.02 - 0.008];
        let f = contact_force(&m, &t, c, [0.0, 0.0], 0.02, &mut b);
        assert!((f.normal - 700.0).abs() < 5.0);
        // Moved 1 mm while stuck: the bristle pulls back with k · 1 mm.
        let f = contact_force(&m, &t, [0.001, c[1]], [0.0, 0.0], 0.02, &mut b);
        assert!((f.tangential + 50.0).abs() < 1.0, "{f:?}");
        // Moved 5 cm: slips at μ F_n.
        let f = contact_force(&m, &t, [0.05, c[1]], [0.0, 0.0], 0.02, &mut b);
        assert!((f.tangential + 0.8 * f.normal).abs() < 1.0, "{f:?}");
        // Lifted: no force, and the bristle lets go.
        let f = contact_force(&m, &t, [0.05, 0.1], [0.0, 0.0], 0.02, &mut b);
        assert_eq!(f, ContactForce::default());
    }
}
