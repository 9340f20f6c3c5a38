//! Procedural objects of the ten paper tasks, with the part names of
//! examples/TASKS.md, in each object's own frame: origin on the table,
//! z up, and local +x pointing at the labelled ("head") end of its
//! vector parts, so placement can keep heads away from the robot.

use super::builder::*;
use super::shapes::{Face, Primitive, Solid};
use crate::scene::model::PartGeometry;
use nalgebra::{Point3, Unit, Vector3};

pub use super::builder::{Labels, ObjectSpec};

/// Hammer: handle along +x, head a cylinder across it at the +x end;
/// the striking face is the head's end cap on `face_side` (±1) of y.
pub fn hammer(l: &mut Labels, face_side: f64) -> ObjectSpec {
    let mut s = Spec::new("hammer", l, 0.17);
    let (len, r, hr, hl) = (0.22, 0.01, 0.018, 0.10);
    let x0 = -0.13;
    let h = s.part("handle", l, vector([x0, 0.0, r], [x0 + len, 0.0, r]));
    s.add(rod(
        Point3::new(x0, 0.0, r),
        Point3::new(x0 + len, 0.0, r),
        r,
        WOOD,
        h,
    ));
    let hx = x0 + len + hr;
    let face = s.part(
        "face",
        l,
        PartGeometry::Surface {
            center: Point3::new(hx, face_side * hl / 2.0, hr),
            normal: Unit::new_normalize(Vector3::new(0.0, face_side, 0.0)),
        },
    );
    let head = rod(
        Point3::new(hx, -hl / 2.0, hr),
        Point3::new(hx, hl / 2.0, hr),
        hr,
        STEEL,
        s.body(),
    );
    // The rod's local +z runs towards +y: Top is the +y cap.
    s.add(head.with_face(
        if face_side > 0.0 {
            Face::Top
        } else {
            Face::Bottom
        },
        face,
    ));
    s.done()
}

/// Nail standing on its wood block (a separate object).
pub fn nail(l: &mut Labels) -> Vec<ObjectSpec> {
    let mut block = Spec::new("wood_block", l, 0.07).free_yaw();
    block.add(cuboid(
        at(0.0, 0.0, 0.02),
        [0.08, 0.08, 0.04],
        WOOD,
        block.body(),
    ));
    let mut s = Spec::new("nail", l, 0.0).free_yaw();
    let top = 0.04 + 0.05;
    let head = s.part("head", l, up_surface(0.0, 0.0, top));
    s.add(rod(
        Point3::new(0.0, 0.0, 0.04),
        Point3::new(0.0, 0.0, top - 0.004),
        0.003,
        STEEL,
        s.body(),
    ));
    s.add(disc(at(0.0, 0.0, top - 0.002), 0.015, 0.004, STEEL, head));
    vec![block.done(), s.done()]
}

/// Scissors: finger-loop plate at −x, blades towards +x.
pub fn scissors(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("scissors", l, 0.12);
    let t = 0.006;
    // Two finger loops, 1 cm tall: something a gripper can close on.
    let loop_h = 0.01;
    let handle = s.part("handle", l, up_surface(-0.05, 0.0, loop_h));
    for y in [-0.02, 0.02] {
        s.add(disc(
            at(-0.05, y, loop_h / 2.0),
            0.019,
            loop_h,
            [0.8, 0.15, 0.15],
            handle,
        ));
    }
    let blades = s.part(
        "blades",
        l,
        vector([-0.02, 0.0, t / 2.0], [0.1, 0.0, t / 2.0]),
    );
    s.add(cuboid(
        at(0.04, 0.0, t / 2.0),
        [0.12, 0.018, t],
        STEEL,
        blades,
    ));
    s.done()
}

/// A book lying flat (distractor for find_scissors).
pub fn book(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("book", l, 0.13).free_yaw();
    let cover = s.part("cover", l, up_surface(0.0, 0.0, 0.03));
    s.add(
        cuboid(
            at(0.0, 0.0, 0.015),
            [0.15, 0.21, 0.03],
            [0.15, 0.3, 0.6],
            s.body(),
        )
        .with_face(Face::Box(2, true), cover),
    );
    s.done()
}

/// Stick lying on the table, head at +x.
pub fn stick(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("stick", l, 0.13);
    let r = 0.007;
    let shaft = s.part("shaft", l, vector([-0.125, 0.0, r], [0.125, 0.0, r]));
    s.add(rod(
        Point3::new(-0.125, 0.0, r),
        Point3::new(0.125, 0.0, r),
        r,
        [0.7, 0.5, 0.25],
        shaft,
    ));
    s.done()
}

/// Button: a box base with a round top.
pub fn button(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("button", l, 0.06).free_yaw();
    s.add(cuboid(
        at(0.0, 0.0, 0.015),
        [0.08, 0.08, 0.03],
        DARK,
        s.body(),
    ));
    let top = s.part("top", l, up_surface(0.0, 0.0, 0.045));
    s.add(
        disc(
            at(0.0, 0.0, 0.0375),
            0.025,
            0.015,
            [0.85, 0.1, 0.1],
            s.body(),
        )
        .with_face(Face::Top, top)
        .moving(),
    );
    s.done()
}

/// Drawer cabinet facing −x (the robot), handle along y on the front.
/// `open`: the tray is pulled out 0.14 m and its floor is visible.
pub fn drawer(l: &mut Labels, open: bool) -> ObjectSpec {
    let mut s = Spec::new("drawer", l, 0.2);
    s.0.head_yaw = None;
    s.0.fixed_yaw = Some(0.0);
    s.0.min_abs_y = 0.12;
    s.0.min_x = 0.56;
    let (depth, width) = (0.24, 0.3);
    let wood = [0.78, 0.7, 0.55];
    // Closed, the front is a 28 × 20 cm surface; open, a low tray lip (not
    // a named part: it is too slender to model as a surface).
    let front_h = if open { 0.025 } else { 0.2 };
    s.add(cuboid(
        at(0.02, 0.0, 0.11),
        [depth, width, 0.22],
        wood,
        s.body(),
    ));
    let out = if open { 0.14 } else { 0.0 };
    let fx = -depth / 2.0 + 0.02 - out - 0.01;
    let plate = cuboid(
        at(fx, 0.0, front_h / 2.0 + 0.005),
        [0.02, width - 0.02, front_h],
        [0.85, 0.78, 0.62],
        s.body(),
    );
    if open {
        s.add(plate);
    } else {
        let front = s.part(
            "front",
            l,
            PartGeometry::Surface {
                center: Point3::new(fx - 0.01, 0.0, front_h / 2.0 + 0.005),
                normal: -Vector3::x_axis(),
            },
        );
        s.add(plate.with_face(Face::Box(0, false), front));
    }
    let hx = fx - 0.01 - 0.018;
    let hz = front_h / 2.0 + 0.005;
    let handle = s.part("handle", l, vector([hx, -0.06, hz], [hx, 0.06, hz]));
    s.add(rod(
        Point3::new(hx, -0.06, hz),
        Point3::new(hx, 0.06, hz),
        0.008,
        STEEL,
        handle,
    ));
    s.add(cuboid(
        at(hx + 0.009, -0.05, hz),
        [0.018, 0.01, 0.01],
        STEEL,
        s.body(),
    ));
    s.add(cuboid(
        at(hx + 0.009, 0.05, hz),
        [0.018, 0.01, 0.01],
        STEEL,
        s.body(),
    ));
    if open {
        // Tray: floor and low side/back walls in front of the cabinet.
        let (x0, x1) = (fx + 0.01, -depth / 2.0 + 0.02);
        let floor_top = 0.02;
        let interior = s.part("interior", l, up_surface((x0 + x1) / 2.0, 0.0, floor_top));
        s.add(
            cuboid(
                at((x0 + x1) / 2.0, 0.0, floor_top / 2.0),
                [x1 - x0, width - 0.02, floor_top],
                wood,
                s.body(),
            )
            .with_face(Face::Box(2, true), interior),
        );
        for side in [-1.0, 1.0] {
            s.add(cuboid(
                at((x0 + x1) / 2.0, side * (width / 2.0 - 0.015), 0.0275),
                [x1 - x0, 0.01, 0.015],
                wood,
                s.body(),
            ));
        }
    }
    // Everything but the cabinet (the first primitive) slides with the tray.
    for p in s.0.prims.iter_mut().skip(1) {
        p.moving = true;
    }
    s.done()
}

/// Kettle: body cylinder, a top handle bar along x, spout rising towards +x.
pub fn kettle(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("kettle", l, 0.13);
    // Turned well sideways: a spout pointing straight away from the
    // robot-side cameras hides behind the body.
    s.0.head_yaw = Some((55f64.to_radians(), 75f64.to_radians()));
    let (r, h) = (0.075, 0.16);
    let body = [0.75, 0.75, 0.78];
    s.add(disc(at(0.0, 0.0, h / 2.0), r, h, body, s.body()));
    let hz = h + 0.06;
    let handle = s.part("handle", l, vector([-0.05, 0.0, hz], [0.05, 0.0, hz]));
    s.add(rod(
        Point3::new(-0.05, 0.0, hz),
        Point3::new(0.05, 0.0, hz),
        0.01,
        DARK,
        handle,
    ));
    for x in [-0.05, 0.05] {
        s.add(rod(
            Point3::new(x, 0.0, h),
            Point3::new(x, 0.0, hz - 0.01),
            0.007,
            DARK,
            s.body(),
        ));
    }
    let (a, b) = ([r - 0.004, 0.0, 0.1], [r + 0.085, 0.0, 0.19]);
    let spout = s.part("spout", l, vector(a, b));
    s.add(rod(Point3::from(a), Point3::from(b), 0.009, body, spout));
    s.done()
}

/// Funnel: a wide open tube on a thin stem; the mouth is its rim.
pub fn funnel(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("funnel", l, 0.08).free_yaw();
    let color = [0.2, 0.6, 0.3];
    s.add(rod(
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.0, 0.0, 0.08),
        0.012,
        color,
        s.body(),
    ));
    let mouth = s.part("mouth", l, up_surface(0.0, 0.0, 0.14));
    s.add(tube(0.0, 0.0, 0.08, 0.07, 0.062, 0.06, color, s.body()).with_face(Face::Top, mouth));
    s.done()
}

/// Eraser with its protective cover over the −x half.
pub fn eraser(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("eraser", l, 0.05).free_yaw();
    let body = s.part("body", l, up_surface(0.02125, 0.0, 0.014));
    s.add(cuboid(
        at(0.0, 0.0, 0.007),
        [0.08, 0.03, 0.014],
        [0.95, 0.92, 0.88],
        body,
    ));
    let cover = s.part("cover", l, up_surface(-0.02, 0.0, 0.018));
    s.add(cuboid(
        at(-0.02, 0.0, 0.009),
        [0.045, 0.034, 0.018],
        [0.1, 0.35, 0.8],
        cover,
    ));
    s.done()
}

/// Flower lying on the table: petals at −x, the cut end of the stem at +x.
pub fn flower(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("flower", l, 0.15);
    let r = 0.007;
    let stem = s.part("stem", l, vector([-0.09, 0.0, r], [0.14, 0.0, r]));
    s.add(rod(
        Point3::new(-0.09, 0.0, r),
        Point3::new(0.14, 0.0, r),
        r,
        [0.2, 0.55, 0.15],
        stem,
    ));
    let petals = s.part("petals", l, up_surface(-0.12, 0.0, 0.012));
    s.add(disc(
        at(-0.12, 0.0, 0.006),
        0.035,
        0.012,
        [0.9, 0.3, 0.6],
        petals,
    ));
    s.done()
}

/// Vase: a tall tube; the mouth is its rim.
pub fn vase(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("vase", l, 0.05).free_yaw();
    let mouth = s.part("mouth", l, up_surface(0.0, 0.0, 0.2));
    s.add(
        tube(
            0.0,
            0.0,
            0.0,
            0.042,
            0.032,
            0.2,
            [0.3, 0.45, 0.75],
            s.body(),
        )
        .with_face(Face::Top, mouth),
    );
    s.done()
}

/// Glasses set down open, resting on their temples: lenses and the top
/// bar (along x) 3 cm above the table.
pub fn glasses(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("glasses", l, 0.12);
    let z = 0.03;
    let lenses = s.part("lenses", l, up_surface(0.0, 0.0, z));
    for x in [-0.035, 0.035] {
        s.add(disc(
            at(x, 0.0, z - 0.002),
            0.028,
            0.004,
            [0.55, 0.75, 0.8],
            lenses,
        ));
    }
    let frame = s.part("frame", l, vector([-0.068, 0.034, z], [0.068, 0.034, z]));
    s.add(rod(
        Point3::new(-0.068, 0.034, z),
        Point3::new(0.068, 0.034, z),
        0.005,
        DARK,
        frame,
    ));
    for x in [-0.066, 0.066] {
        s.add(rod(
            Point3::new(x, 0.03, z),
            Point3::new(x, -0.1, 0.003),
            0.003,
            DARK,
            s.body(),
        ));
    }
    s.done()
}

/// Shelf: a box whose top is 20 cm above the table.
pub fn shelf(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("shelf", l, 0.17).free_yaw();
    let top = s.part("top", l, up_surface(0.0, 0.0, 0.2));
    s.add(
        cuboid(
            at(0.0, 0.0, 0.1),
            [0.22, 0.22, 0.2],
            [0.6, 0.5, 0.4],
            s.body(),
        )
        .with_face(Face::Box(2, true), top),
    );
    s.done()
}

/// Spoon: round handle towards +x, bowl at the +x end.
pub fn spoon(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("spoon", l, 0.11);
    let r = 0.007;
    let handle = s.part("handle", l, vector([-0.1, 0.0, r], [0.04, 0.0, r]));
    s.add(rod(
        Point3::new(-0.1, 0.0, r),
        Point3::new(0.04, 0.0, r),
        r,
        STEEL,
        handle,
    ));
    let bowl = s.part("bowl", l, up_surface(0.065, 0.0, 0.008));
    s.add(disc(at(0.065, 0.0, 0.004), 0.025, 0.008, STEEL, bowl));
    s.done()
}

/// Cup: an open tube 10 cm tall; the rim is the opening.
pub fn cup(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("cup", l, 0.05).free_yaw();
    let rim = s.part("rim", l, up_surface(0.0, 0.0, 0.1));
    s.add(
        tube(0.0, 0.0, 0.0, 0.042, 0.034, 0.1, [0.9, 0.85, 0.7], s.body())
            .with_face(Face::Top, rim),
    );
    s.done()
}

/// Rasp: round handle at −x, flat blade to the tip at +x.
pub fn rasp(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("rasp", l, 0.16);
    let r = 0.01;
    let handle = s.part("handle", l, vector([-0.15, 0.0, r], [-0.04, 0.0, r]));
    s.add(rod(
        Point3::new(-0.15, 0.0, r),
        Point3::new(-0.04, 0.0, r),
        r,
        [0.7, 0.2, 0.1],
        handle,
    ));
    let t = 0.006;
    let blade = s.part(
        "blade",
        l,
        vector([-0.04, 0.0, t / 2.0], [0.15, 0.0, t / 2.0]),
    );
    s.add(cuboid(
        at(0.055, 0.0, t / 2.0),
        [0.19, 0.024, t],
        [0.4, 0.4, 0.42],
        blade,
    ));
    s.done()
}

/// Brush (distractor tool): handle and a bristle block.
pub fn brush(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("brush", l, 0.12);
    let r = 0.01;
    let handle = s.part("handle", l, vector([-0.1, 0.0, r], [0.03, 0.0, r]));
    s.add(rod(
        Point3::new(-0.1, 0.0, r),
        Point3::new(0.03, 0.0, r),
        r,
        [0.3, 0.2, 0.6],
        handle,
    ));
    let bristles = s.part("bristles", l, up_surface(0.06, 0.0, 0.025));
    s.add(cuboid(
        at(0.06, 0.0, 0.0125),
        [0.06, 0.035, 0.025],
        [0.9, 0.8, 0.3],
        bristles,
    ));
    s.done()
}

/// A pile of hex nuts (short cylinders) with coplanar tops.
pub fn nuts(l: &mut Labels) -> ObjectSpec {
    let mut s = Spec::new("nuts", l, 0.06).free_yaw();
    let h = 0.009;
    let pile = s.part("pile", l, up_surface(0.0, 0.0, h));
    s.add(disc(at(0.0, 0.0, h / 2.0), 0.011, h, STEEL, pile));
    for k in 0..6 {
        let a = k as f64 * std::f64::consts::TAU / 6.0;
        s.add(disc(
            at(0.024 * a.cos(), 0.024 * a.sin(), h / 2.0),
            0.011,
            h,
            STEEL,
            pile,
        ));
    }
    s.done()
}

/// Distractor objects with no named parts.
pub fn distractor(l: &mut Labels, kind: usize) -> ObjectSpec {
    match kind % 3 {
        0 => {
            let mut s = Spec::new("block", l, 0.05).free_yaw();
            s.add(cuboid(
                at(0.0, 0.0, 0.025),
                [0.05, 0.05, 0.05],
                [0.9, 0.6, 0.1],
                s.body(),
            ));
            s.done()
        }
        1 => {
            let mut s = Spec::new("can", l, 0.05).free_yaw();
            s.add(disc(
                at(0.0, 0.0, 0.06),
                0.033,
                0.12,
                [0.8, 0.1, 0.2],
                s.body(),
            ));
            s.done()
        }
        _ => {
            let mut s = Spec::new("box", l, 0.07).free_yaw();
            s.add(Primitive::new(
                rotated(0.0, 0.0, 0.03, Vector3::z(), 0.3),
                Solid::Box {
                    half: Vector3::new(0.05, 0.035, 0.03),
                },
                [0.3, 0.6, 0.9],
                s.body(),
            ));
            s.done()
        }
    }
}
