//! Which side of each consistently wound piece is its front: the side that faces the lights
//! and the rest of the scene, by rays from points on the piece to both sides.
//!
//! Evidence, in order, the first that speaks deciding:
//! 1. the file's vertex normals, where they cover most of the piece and agree with one
//!    winding on nearly all of it;
//! 2. direct light each side passes on to the scene: the luminance-weighted irradiance from
//!    point, spot and directional lights, skies and emitting surfaces' fronts, times the share
//!    of that side's view the scene fills (see [`super::outlook`]). The outside of a room or
//!    a level sees nothing, so the sun and sky on it, however strong, do not outvote the light
//!    through its windows; a lone object in the open sees nothing from either side and is
//!    left to the later stages. Pieces that emit are decided first, without other emitters,
//!    so that the others see their final fronts;
//! 3. for an emitting piece that sees no light: the side whose rays meet other pieces (a hit
//!    on the piece itself is neither side's: the inside of a closed block sees only itself,
//!    the outside of a closed level sees nothing); a hit closer than a hundredth of the scene
//!    counts in proportion to its distance, so that a panel mounted on a ceiling faces away
//!    from it;
//! 4. for any other piece that passes no light on: the side whose rays meet the fronts of
//!    pieces already decided, in rounds (a consistently wound scene shows fronts to fronts;
//!    the jamb of a window, lit only on its outside, faces the room it sees).
//!
//! Normals, light and fronts decide only when one side's evidence is clearly stronger; an
//! emitting piece's geometry decides whenever its sides differ at all. A piece that none
//! decides (evidence weak, or exactly the same on both sides) takes, at the end, the side
//! favoured by the first of these that differs at all: the direct light passed on, the decided
//! fronts seen, the direct light received (a lone object in the open faces its light), the
//! geometry met rather than escaping, facing the centre of the scene's bounds, and
//! last the winding its first face has in canonical order. None of these reads the winding
//! the piece was given, and every ray is drawn from the faces' canonical order: a copy of the
//! scene with every face reversed ends with the same fronts.

mod direct;

use glam::Vec3;
use radiosity_formfactor::Visibility;
use radiosity_scene::Scene;
use rayon::prelude::*;

use direct::{EmitterPoint, emitter_pool, is_emitter};

use super::outlook::{Looker, Outlook, Skies};
use super::pieces::{NONE, Pieces};
use super::{Faces, cosine_direction, point_in_face, unit_random};

/// Most sample points on one piece.
const MAX_SAMPLES: usize = 64;
/// Sample points per face of a small piece (at least [`MIN_SAMPLES`]).
const SAMPLES_PER_FACE: usize = 4;
/// Fewest sample points on one piece.
const MIN_SAMPLES: usize = 16;
/// Points on emitting surfaces each sample point looks at.
const EMITTER_PICKS: usize = 8;
/// Points in the pool over all emitting surfaces.
const EMITTER_POOL: usize = 1024;
/// Geometry rays per sample point and side.
const GEOMETRY_RAYS: usize = 4;
/// Rays per sample point and side that measure its outlook (the scene it sees, the sky).
const OUTLOOK_RAYS: usize = 4;
/// One side's light must exceed the other's by this factor to decide.
const LIGHT_CLEAR: f64 = 4.0;
/// One side's hits on decided fronts must exceed the other's by this factor to decide.
const GEOMETRY_CLEAR: f64 = 2.0;
/// Rounds of [`Stage::Fronts`]: each decides pieces that see the fronts of pieces decided
/// before.
const FRONTS_ROUNDS: usize = 4;
/// Vertex normals decide when they cover this fraction of a piece's area...
const NORMALS_COVER: f64 = 0.5;
/// ... and agree with one winding on all but this fraction of what they cover.
const NORMALS_AGREE: f64 = 0.8;

/// The pieces' sides.
#[derive(Debug)]
pub(crate) struct Sides {
    /// Per piece: whether it is turned round.
    pub(crate) flip: Vec<bool>,
    /// Rays cast.
    pub(crate) rays: u64,
}

/// What every piece's decision reads.
struct Context<'a> {
    scene: &'a Scene,
    faces: &'a Faces,
    pieces: &'a Pieces,
    visibility: &'a Visibility,
    /// Per face: its unit normal as its piece is wound now.
    normals: Vec<Vec3>,
    /// Per face: whether its piece as wound now gives it its canonical winding.
    canonical_now: Vec<bool>,
    /// The centre of the scene's bounds.
    centre: Vec3,
    emitters: Vec<EmitterPoint>,
    /// Rays that measure the sides' outlooks.
    looker: Looker<'a>,
    /// Per piece: whether it has an emitting face.
    emits: Vec<bool>,
    epsilon: f32,
    reach: f32,
    near: f32,
}

/// Chooses every piece's side.
pub(crate) fn choose(
    scene: &Scene,
    faces: &Faces,
    pieces: &Pieces,
    visibility: &Visibility,
) -> Sides {
    let turned = |f: usize| pieces.piece_of[f] != NONE && pieces.against[f];
    let normals: Vec<Vec3> = (0..faces.len())
        .map(|f| {
            if turned(f) {
                -faces.normals[f]
            } else {
                faces.normals[f]
            }
        })
        .collect();
    let canonical_now = (0..faces.len())
        .map(|f| faces.canonical[f] != turned(f))
        .collect();
    let (lo, hi) = scene.bounds();
    let mut emits = vec![false; pieces.len()];
    for (f, &p) in pieces.piece_of.iter().enumerate() {
        if p != NONE && is_emitter(scene, faces, f) {
            emits[p as usize] = true;
        }
    }
    let diagonal = visibility.diagonal().max(f32::MIN_POSITIVE);
    let mut ctx = Context {
        scene,
        faces,
        pieces,
        visibility,
        emitters: Vec::new(),
        looker: Looker {
            visibility,
            skies: Skies::of(scene),
            reach: 4.0 * diagonal,
        },
        normals,
        canonical_now,
        centre: (lo + hi) * 0.5,
        emits,
        epsilon: visibility.epsilon(),
        reach: 4.0 * diagonal,
        near: 0.01 * diagonal,
    };
    ctx.emitters = emitter_pool(&ctx);
    let n = pieces.len();
    let mut decided: Vec<Option<bool>> = vec![None; n];
    // Per piece: the direct light its front and back pass on to the scene, and receive, from
    // the last stage that measured them.
    let mut light = vec![[[0.0f64; 2]; 2]; n];
    let mut rays = 0;
    let stages = [
        (
            Stage::Lights {
                other_emitters: false,
            },
            Some(true),
        ),
        (
            Stage::Lights {
                other_emitters: false,
            },
            Some(false),
        ),
        (Stage::Openness, Some(true)),
        (
            Stage::Lights {
                other_emitters: true,
            },
            Some(false),
        ),
    ]
    .into_iter()
    .chain(std::iter::repeat_n(
        (Stage::Fronts, Some(false)),
        FRONTS_ROUNDS,
    ))
    .chain([(Stage::Last, None)]);
    for (stage, emitting) in stages {
        if matches!(stage, Stage::Fronts | Stage::Last) && decided.iter().all(Option::is_some) {
            break;
        }
        let verdicts: Vec<(usize, Verdict)> = (0..n)
            .into_par_iter()
            .filter(|&p| decided[p].is_none() && emitting.is_none_or(|e| ctx.emits[p] == e))
            .map(|p| (p, ctx.decide(p, stage, &decided, light[p])))
            .collect();
        for (p, verdict) in verdicts {
            decided[p] = verdict.turn;
            rays += verdict.rays;
            if let Some(seen) = verdict.light {
                light[p] = seen;
            }
        }
        if stage == Stage::Openness {
            // The other pieces see the emitters' final fronts.
            for e in &mut ctx.emitters {
                let p = pieces.piece_of[e.face as usize];
                if p != NONE && decided[p as usize] == Some(true) {
                    e.n = -e.n;
                }
            }
        }
    }
    let flip = decided.iter().map(|d| d == &Some(true)).collect();
    Sides { flip, rays }
}

/// A stage's verdict on one piece.
struct Verdict {
    /// Whether the piece turns, or `None` if the stage's evidence is not clear.
    turn: Option<bool>,
    /// The direct light its front and back pass on to the scene, and receive, at a stage
    /// that measures them.
    light: Option<[[f64; 2]; 2]>,
    /// Rays cast.
    rays: u64,
}

/// Whether the back's evidence is clearly (`factor` times) stronger than the front's (turn),
/// or the front's than the back's (keep), or neither.
fn clear([front, back]: [f64; 2], factor: f64) -> Option<bool> {
    if back > factor * front {
        Some(true)
    } else if front > factor * back {
        Some(false)
    } else {
        None
    }
}

/// Whether the back's evidence is stronger than the front's, if they differ at all.
fn differs([front, back]: [f64; 2]) -> Option<bool> {
    (front != back).then_some(back > front)
}

/// A sample point on a piece: position, face and the area it stands for.
struct Sample {
    p: Vec3,
    face: usize,
    weight: f64,
}

impl Context<'_> {
    /// Piece `p`'s verdict at `stage`; `decided` holds the verdicts so far and `light` the
    /// direct light the piece's front and back passed on and received at the last stage that
    /// measured them.
    fn decide(
        &self,
        p: usize,
        stage: Stage,
        decided: &[Option<bool>],
        [passed, received]: [[f64; 2]; 2],
    ) -> Verdict {
        let first = stage
            == Stage::Lights {
                other_emitters: false,
            };
        if first && let Some(turn) = self.normals_say(p) {
            return Verdict {
                turn: Some(turn),
                light: None,
                rays: 0,
            };
        }
        let samples = self.samples(p);
        let mut rays = 0;
        // Per side (front, back): direct light passed on and received, or the decided fronts
        // and the geometry met.
        let (mut on, mut seen) = ([0.0f64; 2], [0.0f64; 2]);
        let (mut fronts, mut open) = ([0.0f64; 2], [0.0f64; 2]);
        for (i, s) in samples.iter().enumerate() {
            match stage {
                Stage::Lights { other_emitters } => {
                    let l = self.light(p, s, i as u64, other_emitters, &mut rays);
                    // Without a sky, a side that no light reaches needs no outlook.
                    let sky = !self.looker.skies.is_empty();
                    let need = [sky || l[0] > 0.0, sky || l[1] > 0.0];
                    let outlook = self.outlooks(p, s, i as u64, need, &mut rays);
                    for side in 0..2 {
                        let e = l[side] + outlook[side].sky;
                        seen[side] += e * s.weight;
                        on[side] += e * outlook[side].seen * s.weight;
                    }
                }
                Stage::Openness | Stage::Fronts | Stage::Last => {
                    let [f, o] = self.geometry(p, s, i as u64, decided, &mut rays);
                    for side in 0..2 {
                        fronts[side] += f[side] * s.weight;
                        open[side] += o[side] * s.weight;
                    }
                }
            }
        }
        let turn = match stage {
            Stage::Lights { .. } => clear(on, LIGHT_CLEAR),
            Stage::Openness => self.tie_break(p, &[open]),
            Stage::Fronts => clear(fronts, GEOMETRY_CLEAR),
            Stage::Last => clear(fronts, GEOMETRY_CLEAR)
                .or_else(|| self.tie_break(p, &[passed, fronts, received, open])),
        };
        Verdict {
            turn,
            light: matches!(stage, Stage::Lights { .. }).then_some([on, seen]),
            rays,
        }
    }

    /// The verdict on piece `p` when no evidence is clear: the first of `evidence` (per side,
    /// front and back) that differs at all, else the side that faces the centre of the
    /// scene's bounds (area-weighted over the piece), else the canonical winding of its first
    /// face. None of these depends on the winding the piece was given.
    fn tie_break(&self, p: usize, evidence: &[[f64; 2]]) -> Option<bool> {
        if let Some(turn) = evidence.iter().find_map(|&e| differs(e)) {
            return Some(turn);
        }
        let members = self.pieces.faces_of(p);
        let facing: f64 = members
            .iter()
            .map(|&f| {
                let f = f as usize;
                let to_centre = self.centre - self.faces.centroids[f];
                f64::from(self.faces.areas[f]) * f64::from(self.normals[f].dot(to_centre))
            })
            .sum();
        if facing != 0.0 {
            return Some(facing < 0.0);
        }
        Some(!self.canonical_now[members[0] as usize])
    }

    /// The vertex normals' verdict on piece `p`, if they give a clear one.
    fn normals_say(&self, p: usize) -> Option<bool> {
        let (mut piece_area, mut covered, mut agree) = (0.0f64, 0.0f64, 0.0f64);
        for &f in self.pieces.faces_of(p) {
            let f = f as usize;
            let a = f64::from(self.faces.areas[f]);
            piece_area += a;
            if let Some(normals) = &self.faces.polygon(self.scene, f).normals {
                let dot = |n: &Vec3| n.dot(self.normals[f]);
                // Summed in the corners' canonical order.
                let dot: f32 = if self.faces.canonical[f] {
                    normals.iter().map(dot).sum()
                } else {
                    normals.iter().rev().map(dot).sum()
                };
                covered += a;
                agree += a * f64::from(dot.signum()) * f64::from(u8::from(dot != 0.0));
            }
        }
        (covered > 0.0 && covered >= NORMALS_COVER * piece_area)
            .then_some(agree)
            .filter(|agree| agree.abs() >= NORMALS_AGREE * covered)
            .map(|agree| agree < 0.0)
    }

    /// Sample points over piece `p`, stratified by area.
    fn samples(&self, p: usize) -> Vec<Sample> {
        let members = self.pieces.faces_of(p);
        let n = (SAMPLES_PER_FACE * members.len()).clamp(MIN_SAMPLES, MAX_SAMPLES);
        let mut cdf = Vec::with_capacity(members.len());
        let mut total = 0.0f64;
        for &f in members {
            total += f64::from(self.faces.areas[f as usize]);
            cdf.push(total);
        }
        (0..n)
            .map(|i| {
                let key = (p as u64) << 8 | i as u64;
                let u = (i as f64 + f64::from(unit_random(3, key, 0))) / n as f64;
                let k = cdf
                    .partition_point(|&c| c < u * total)
                    .min(members.len() - 1);
                let face = members[k] as usize;
                Sample {
                    p: point_in_face(self.faces, face, 4, key),
                    face,
                    weight: total / n as f64,
                }
            })
            .collect()
    }

    /// The outlook of each side (front, back) of sample `s` on piece `p` that is `need`ed
    /// (else nothing), its rays drawn for the face's canonical side, whichever of the two it
    /// is now.
    fn outlooks(
        &self,
        p: usize,
        s: &Sample,
        i: u64,
        need: [bool; 2],
        rays: &mut u64,
    ) -> [Outlook; 2] {
        let n = self.normals[s.face];
        let canonical = self.canonical_now[s.face];
        let canonical_n = if canonical { n } else { -n };
        let mut sides = [Outlook::default(); 2];
        for (k_side, side_n) in [canonical_n, -canonical_n].into_iter().enumerate() {
            let side = k_side ^ usize::from(!canonical);
            if !need[side] {
                continue;
            }
            let stream = (30 + k_side * OUTLOOK_RAYS) as u64;
            sides[side] = self.looker.outlook(
                s.p + side_n * self.epsilon,
                side_n,
                OUTLOOK_RAYS,
                (stream, (p as u64) << 8 | i),
                rays,
            );
        }
        sides
    }

    /// Rays from sample `s` on piece `p` to each side (front, back): those that meet the
    /// front of a piece already decided (or a two-sided face), and those that meet other
    /// pieces, weighted by distance up to [`Context::near`]. Each side's rays are drawn for
    /// the face's canonical side, whichever of the two it is now.
    fn geometry(
        &self,
        p: usize,
        s: &Sample,
        i: u64,
        decided: &[Option<bool>],
        rays: &mut u64,
    ) -> [[f64; 2]; 2] {
        let n = self.normals[s.face];
        let canonical = self.canonical_now[s.face];
        let (mut fronts, mut open) = ([0.0f64; 2], [0.0f64; 2]);
        let canonical_n = if canonical { n } else { -n };
        for (k_side, side_n) in [canonical_n, -canonical_n].into_iter().enumerate() {
            let side = k_side ^ usize::from(!canonical);
            let from = s.p + side_n * self.epsilon;
            for k in 0..GEOMETRY_RAYS {
                let key = (p as u64) << 8 | i;
                let stream = (k_side * GEOMETRY_RAYS + k) as u64;
                let dir = cosine_direction(
                    side_n,
                    unit_random(6 + stream, key, 0),
                    unit_random(6 + stream, key, 1),
                );
                *rays += 1;
                let Some(hit) = self.visibility.closest_hit(from, dir, self.reach) else {
                    continue;
                };
                let face = hit.element as usize;
                let q = self.pieces.piece_of[face];
                if q == p as u32 {
                    continue;
                }
                open[side] += f64::from((hit.t / self.near).min(1.0));
                fronts[side] += match decided.get(q as usize) {
                    Some(Some(turned)) => {
                        let n_hit = if *turned {
                            -self.normals[face]
                        } else {
                            self.normals[face]
                        };
                        if dir.dot(n_hit) < 0.0 { 1.0 } else { 0.0 }
                    }
                    // Two-sided faces show a front to every side.
                    _ if q == NONE => 1.0,
                    _ => 0.0,
                };
            }
        }
        [fronts, open]
    }
}

/// The stages of evidence, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// Vertex normals (first stage only), then direct light; emitters in other pieces count
    /// once the emitting pieces are decided.
    Lights { other_emitters: bool },
    /// Emitting pieces that see no light: the side whose rays meet other pieces.
    Openness,
    /// Pieces that see no light: the side whose rays meet the fronts of decided pieces.
    Fronts,
    /// Pieces still undecided: as [`Stage::Fronts`], else the weaker evidence in turn.
    Last,
}
