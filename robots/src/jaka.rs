//! The JAKA Zu family: Zu 3, 5, 7, 12, 18, 20, 30, and the ZU18 of the paper's Table 2.
//!
//! No DH table published by JAKA itself is known; the numbers are read off JAKA's official URDFs
//! (`JAKARobotics/jaka_ros2`, `src/jaka_description/urdf/jaka_zu*.urdf`). Every JAKA joint origin
//! there has the form `xyz = (a, y, z)`, `rpy = (alpha, 0, 0)`, axis `+z`, which is Craig's MDH
//! `Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)` with `d_i = z` (alpha = 0) or
//! `d_i = -y / sin(alpha)` (alpha = +-90 deg); all theta offsets are 0. The vendor files write
//! alpha = 90 deg as `1.5708`; these models use exact 90 deg (the 3.7e-6 rad rounding moves the
//! flange by up to a few micrometres, see the crate docs).
//!
//! Frames, as in the vendor URDFs: base frame = link `world` (the root), tip = the link of joint 6
//! (`Link_6`, the tool flange), no tool offset, so forward kinematics compares with ROS tools
//! directly. Joint limits (rad) as in the vendor files: J1, J5, J6 `[-6.28, 6.28]`, J2 and J4
//! `[-1.48, 4.62]`, J3 `[-3.05, 3.05]`. Joints 2, 3 and 4 are parallel: joints 3 and 4 carry a
//! Hayati beta (nominal 0, [`BetaPlacement::Hayati`](calib::BetaPlacement::Hayati), the placement
//! for real calibration). Lengths in mm.
//!
//! Joint names: the vendor's `joint_1` .. `joint_6`, in every JAKA type (the tables give them in
//! `joint_names`, the project's URDFs name their joints so), so that the model and URDF files
//! written for a JAKA robot, and the CSV columns read by default, line up with JAKA's tools.
//!
//! Zu 3, 5, 20 and 30 have offsets that plain MDH rows cannot hold (a joint origin off the
//! common normal, a base offset off the x axis). They are written into the project's own URDFs
//! (`robots/urdf/jaka_zu{3,5,20,30}.urdf`, from the same numbers, exact 90 deg) and converted
//! exactly by calib's URDF import at compile time:
//!
//! - a `y` offset of joint 4 (between the parallel axes 3 and 4) becomes
//!   `a3 = hypot(a3, y)` with `theta3 = atan2(y, a3)` and `theta4 = -theta3`;
//! - an `x` offset of joint 6 (Zu 20: `(-0.25841, *, 0.25841)` mm, Zu 30: `0.39033` mm) becomes
//!   `a5` (the common normal of axes 5 and 6) and a change of `d5`;
//! - the Zu 3 base offset `(-2, 0, -0.01)` mm meets axis 1 on the base x axis: `a0 = -2`,
//!   `d1 = 150.54`;
//! - the Zu 20/30 axis 1 at `(9.4104, -0.27834)` mm from the `world` origin (5 mm base plus the
//!   joint 1 origin) is off the base x axis: it becomes the base transform
//!   `base = (9.4104, -0.27834, 0, 0, 0, 0)` (mm, rad), which adds 6 parameters (38 in all).
//!
//! Zu 7, 12 and 18 (and the paper's ZU18) carry the link masses of the vendor URDFs'
//! `<inertial>`s, for joint compliance; the project's URDFs of Zu 3, 5, 20 and 30 hold only
//! kinematics, so a compliance model of those reads the vendor URDF itself.

calib_macros::robot! {
    /// JAKA Zu 3 (6 joints, payload 3 kg).
    ///
    /// Numbers (mm, deg), from the official URDF `jaka_zu3.urdf` (see the [module docs](self)):
    /// `d1 = 150.55`, `a2 = 248`, `a3 = 228`, `d4 = -115`, `d5 = 117.5`, `d6 = 106.5`,
    /// `alpha = (0, 90, 0, 0, 90, -90)`; not MDH: base joint `xyz = (-2, 0, -0.01)`, joint 4 origin
    /// `y = +0.011925`. Flange at `q = 0`: `(474.0, 8.5, 33.05)` mm in `world`.
    /// Read from the project's `robots/urdf/jaka_zu3.urdf`. Joint limits (rad): J1, J5, J6
    /// `[-6.28, 6.28]`, J2, J4 `[-1.48, 4.62]`, J3 `[-3.05, 3.05]`.
    pub struct JakaZu3;
    urdf: "urdf/jaka_zu3.urdf";
    base_link: "world";
    tip_link: "Link_6";
    beta: hayati;
}

calib_macros::robot! {
    /// JAKA Zu 5 (6 joints, payload 5 kg).
    ///
    /// Numbers (mm, deg), from the official URDF `jaka_zu5.urdf` (see the [module docs](self)):
    /// `d1 = 120.15`, `a2 = 430`, `a3 = 368.5`, `d4 = -114`, `d5 = 113.5`, `d6 = 107`,
    /// `alpha = (0, 90, 0, 0, 90, -90)`; not MDH: joint 4 origin `y = -0.01185`. Flange at
    /// `q = 0`: `(798.5, 7.0, 6.64)` mm in `world`. Read from the project's
    /// `robots/urdf/jaka_zu5.urdf`. Joint limits (rad): J1, J5, J6 `[-6.28, 6.28]`, J2, J4
    /// `[-1.48, 4.62]`, J3 `[-3.05, 3.05]`.
    pub struct JakaZu5;
    urdf: "urdf/jaka_zu5.urdf";
    base_link: "world";
    tip_link: "Link_6";
    beta: hayati;
}

calib_macros::robot! {
    /// JAKA Zu 7 (6 joints, payload 7 kg).
    ///
    /// Numbers (mm; angles in rad, exact pi/2), from the official URDF `jaka_zu7.urdf` (see the
    /// [module docs](self)): `d1 = 120.15`, `a2 = 360`, `a3 = 303.53`, `d4 = -115.01`,
    /// `d5 = 113.5`, `d6 = 107`, `alpha = (0, 90, 0, 0, 90, -90)` deg. Flange at `q = 0`:
    /// `(663.53, 8.01, 6.65)` mm in `world`. Joint limits (rad) in the `range` column.
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: the `<inertial>`s of the same URDF, moved into these MDH frames.
    pub struct JakaZu7;
    units: mm, rad;
    beta: hayati;
    table {
        a,      d,       alpha,               theta, beta, range,       mass,   com_x,   com_y,   com_z;
        0,      120.15,  0,                   0,     _,    -6.28..6.28, 15.135, -0.0003, 3.3226,  -1.509;
        0,      0,       1.5707963267948966,  0,     _,    -1.48..4.62, 42.872, 180,     0.0005,  -143.08;
        360,    0,       0,                   0,     0,    -3.05..3.05, 16.562, 155.15,  0.0001,  -12.576;
        303.53, -115.01, 0,                   0,     0,    -1.48..4.62, 5.5525, -0.0021, -5.8,    2.6717;
        0,      113.5,   1.5707963267948966,  0,     _,    -6.28..6.28, 6.3339, -0.002,  -2.8893, -2.3428;
        0,      107,     -1.5707963267948966, 0,     _,    -6.28..6.28, 1.4169, 0.0277,  -0.0138, -21.2454;
    }
    joint_names: "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6";
}

calib_macros::robot! {
    /// JAKA Zu 12 (6 joints, payload 12 kg).
    ///
    /// Numbers (mm; angles in rad, exact pi/2), from the official URDF `jaka_zu12.urdf` (see
    /// the [module docs](self)): `d1 = 142.65` (40 from `world` to `Link_0` plus 102.65),
    /// `a2 = 595`, `a3 = 571.5`, `d4 = -131.5`, `d5 = 115`, `d6 = 103.5`,
    /// `alpha = (0, 90, 0, 0, 90, -90)` deg. Flange at `q = 0`: `(1166.5, 28.0, 27.65)` mm in
    /// `world`. The vendor joints are `continuous` with limits; those limits (rad) are in the
    /// `range` column.
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: the `<inertial>`s of the same URDF, moved into these MDH frames.
    pub struct JakaZu12;
    units: mm, rad;
    beta: hayati;
    table {
        a,     d,      alpha,               theta, beta, range,       mass,  com_x,    com_y,    com_z;
        0,     142.65, 0,                   0,     _,    -6.28..6.28, 3.78,  -0.3284,  4.0609,   -25.0109;
        0,     0,      1.5707963267948966,  0,     _,    -1.48..4.62, 12.44, 297.4999, 0.0006,   -166.07;
        595,   0,      0,                   0,     0,    -3.05..3.05, 5.06,  294.2338, -0.0046,  -24.1861;
        571.5, -131.5, 0,                   0,     0,    -1.48..4.62, 0.883, 0.0042,   -15.0339, 2.1659;
        0,     115,    1.5707963267948966,  0,     _,    -6.28..6.28, 1,     0.0039,   4.2649,   -1.8433;
        0,     103.5,  -1.5707963267948966, 0,     _,    -6.28..6.28, 0.22,  -0.7861,  0.0387,   -16.3251;
    }
    joint_names: "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6";
}

calib_macros::robot! {
    /// JAKA Zu 18 (6 joints, payload 18 kg), as in JAKA's URDF.
    ///
    /// Numbers (mm; angles in rad, exact pi/2), from the official URDF `jaka_zu18.urdf` (see
    /// the [module docs](self)): `d1 = 142.65`, `a2 = 510`, `a3 = 400`, `d4 = -154`, `d5 = 115`,
    /// `d6 = 103.5`, `alpha = (0, 90, 0, 0, 90, -90)` deg. Flange at `q = 0`:
    /// `(910.0, 50.5, 27.65)` mm in `world`. Joint limits (rad) in the `range` column.
    ///
    /// The paper's Table 2 ([`JakaZu18Paper`](crate::JakaZu18Paper)) splits the offsets along
    /// the parallel axes 2-4 differently (`d2 = -181.65`, `d4 = 27.65`): only the sum
    /// `d2 + d3 + d4 = -154` matters, so both give the same flange positions; the paper's
    /// robot also has its tool `z_t = 15` mm and its beta placement.
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: the `<inertial>`s of the same URDF, moved into these MDH frames.
    pub struct JakaZu18;
    units: mm, rad;
    beta: hayati;
    table {
        a,   d,      alpha,               theta, beta, range,       mass, com_x,   com_y,   com_z;
        0,   142.65, 0,                   0,     _,    -6.28..6.28, 3.78, -0.0001, 3.9698,  -3.3275;
        0,   0,      1.5707963267948966,  0,     _,    -1.48..4.62, 9.68, 206.86,  0.001,   -180.04;
        510, 0,      0,                   0,     0,    -3.05..3.05, 3.1,  211.4,   0,       -46.052;
        400, -154,   0,                   0,     0,    -1.48..4.62, 0.88, 0.0005,  -3.3874, 3.2625;
        0,   115,    1.5707963267948966,  0,     _,    -6.28..6.28, 1,    0.0004,  1.3456,  -3.1558;
        0,   103.5,  -1.5707963267948966, 0,     _,    -6.28..6.28, 0.22, 0.0223,  0.116,   -21.5574;
    }
    joint_names: "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6";
}

calib_macros::robot! {
    /// JAKA Zu 20 (6 joints, payload 20 kg).
    ///
    /// Numbers (mm, deg), from the official URDF `jaka_zu20.urdf` (see the [module docs](self)):
    /// `d1 = 196.5`, `a2 = 897`, `a3 = 744.5`, `d4 = -188.35`, `d5 = 138.5`, `d6 = 120.5`,
    /// `alpha = (0, 90, 0, 0, 90, -90)`; not MDH: base joint `xyz = (5, 0, 0)`, joint 1 origin
    /// `x = 4.4104`, `y = -0.27834`, joint 6 origin `xyz = (-0.25841, 120.5, 0.25841)`.
    /// Flange at `q = 0`: `(1650.65, 67.57, 57.74)` mm in `world`. Read from the project's
    /// `robots/urdf/jaka_zu20.urdf`; the base offset is the base transform (6 more parameters).
    /// Joint limits (rad): J1, J5, J6 `[-6.28, 6.28]`, J2, J4 `[-1.48, 4.62]`, J3 `[-3.05, 3.05]`.
    pub struct JakaZu20;
    urdf: "urdf/jaka_zu20.urdf";
    base_link: "world";
    tip_link: "Link_6";
    beta: hayati;
}

calib_macros::robot! {
    /// JAKA Zu 30 (6 joints, payload 30 kg).
    ///
    /// Numbers (mm, deg), from the official URDF `jaka_zu30.urdf` (see the [module docs](self)):
    /// `d1 = 196.5`, `a2 = 662.5`, `a3 = 549`, `d4 = -188.35`, `d5 = 138.5`, `d6 = 120.5`,
    /// `alpha = (0, 90, 0, 0, 90, -90)`; not MDH: base joint `xyz = (5, 0, 0)`, joint 1 origin
    /// `x = 4.4104`, `y = -0.27834`, joint 6 origin `x = 0.39033`. Flange at `q = 0`:
    /// `(1221.30, 67.57, 58.00)` mm in `world`. Read from the project's
    /// `robots/urdf/jaka_zu30.urdf`; the base offset is the base transform (6 more parameters).
    /// Joint limits (rad): J1, J5, J6 `[-6.28, 6.28]`, J2, J4 `[-1.48, 4.62]`, J3 `[-3.05, 3.05]`.
    pub struct JakaZu30;
    urdf: "urdf/jaka_zu30.urdf";
    base_link: "world";
    tip_link: "Link_6";
    beta: hayati;
}

calib_macros::robot! {
    /// The JAKA ZU18 exactly as Table 2 of the adaptive-ridge calibration paper, with the
    /// paper's tool (`z_t = 15` mm) and its beta placement (`BetaPlacement::Paper`).
    ///
    /// Source: the paper's Table 2 (nominal geometric parameters of the collaborative robot),
    /// mm and deg; joint ranges (deg) in the `range` column.
    /// For real calibration use Hayati's placement (`MODEL.with_beta_placement`), which models
    /// the 2-3 non-parallelism the paper's placement cannot, or [`JakaZu18`].
    ///
    /// Link masses and centres of mass as in [`JakaZu18`] (JAKA's URDF `<inertial>`s), moved
    /// into the paper's frames 2 and 3 (moved by `d2 = -181.65` mm along their axes).
    pub struct JakaZu18Paper;
    units: mm, deg;
    beta: paper;
    table {
        a,   d,       alpha, theta, beta, range,     mass, com_x,   com_y,   com_z;
        0,   142.65,  0,     0,     _,    -360..360, 3.78, -0.0001, 3.9698,  -3.3275;
        0,   -181.65, 90,    0,     _,    -85..265,  9.68, 206.86,  0.001,   1.61;
        510, 0,       0,     0,     0,    -175..175, 3.1,  211.4,   0,       135.598;
        400, 27.65,   0,     0,     0,    -85..265,  0.88, 0.0005,  -3.3874, 3.2625;
        0,   115,     90,    0,     _,    -360..360, 1,    0.0004,  1.3456,  -3.1558;
        0,   103.5,   -90,   0,     _,    -360..360, 0.22, 0.0223,  0.116,   -21.5574;
    }
    joint_names: "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6";
    tool: 0, 0, 15, 0, 0, 0;
}

calib_macros::robot! {
    /// The same robot as [`JakaZu18Paper`], read from the project's URDF
    /// `robots/urdf/jaka_zu18_paper.urdf` (written from Table 2) through calib's URDF import at
    /// compile time: base link `base_link`, tip link `tool` (the paper's tool point, 15 mm above
    /// the flange), the paper's beta placement.
    pub struct JakaZu18PaperUrdf;
    urdf: "urdf/jaka_zu18_paper.urdf";
    base_link: "base_link";
    tip_link: "tool";
    beta: paper;
}
