//! Common arms: Universal Robots UR5e and UR10, Franka Emika Panda, KUKA LBR iiwa 14 R820.

calib_macros::robot! {
    /// Universal Robots UR5e (6 joints).
    ///
    /// Source: UR's published DH parameters for the UR5e (standard DH, m): `d1 = 0.1625`,
    /// `a2 = -0.425`, `a3 = -0.3922`, `d4 = 0.1333`, `d5 = 0.0997`, `d6 = 0.0996`,
    /// `alpha = (90, 0, 0, 90, -90, 0)` deg. The standard-DH product regroups exactly into
    /// Craig MDH rows with the same numbers (`a_{i-1}`, `alpha_{i-1}` of row `i` = DH `a`,
    /// `alpha` of joint `i - 1`), here in mm and deg.
    ///
    /// Frames as in `ur_description` (ROS 2): base frame `base_link` (which is `base_link_inertia`
    /// turned by 180 deg about z, hence `theta1 = 180` deg), tip `tool0`, no tool offset.
    /// Joint limits (deg): +-360, elbow (joint 3) +-180. Joints 2, 3, 4 are parallel: joints 3
    /// and 4 carry a Hayati beta (nominal 0).
    pub struct Ur5e;
    units: mm, deg;
    beta: hayati;
    table {
        a,      d,     alpha, theta, beta, range;
        0,      162.5, 0,     180,   _,    -360..360;
        0,      0,     90,    0,     _,    -360..360;
        -425,   0,     0,     0,     0,    -180..180;
        -392.2, 133.3, 0,     0,     0,    -360..360;
        0,      99.7,  90,    0,     _,    -360..360;
        0,      99.6,  -90,   0,     _,    -360..360;
    }
}

calib_macros::robot! {
    /// Universal Robots UR10 (CB3, 6 joints), the nominal model of the IPA laser-tracker data.
    ///
    /// Source: UR's published DH parameters for the UR10 (standard DH, m): `d1 = 0.1273`,
    /// `a2 = -0.612`, `a3 = -0.5723`, `d4 = 0.163941`, `d5 = 0.1157`, `d6 = 0.0922`,
    /// `alpha = (90, 0, 0, 90, -90, 0)` deg, regrouped into Craig MDH rows as for [`Ur5e`], here
    /// in mm and deg.
    ///
    /// Frames as in `ur_description` (ROS 2): base frame `base_link` (`theta1 = 180` deg), tip
    /// `tool0`, no tool offset. Joint limits (deg): +-360, elbow (joint 3) +-180. Joints 3 and 4
    /// carry a Hayati beta (nominal 0).
    pub struct Ur10;
    units: mm, deg;
    beta: hayati;
    table {
        a,      d,       alpha, theta, beta, range;
        0,      127.3,   0,     180,   _,    -360..360;
        0,      0,       90,    0,     _,    -360..360;
        -612,   0,       0,     0,     0,    -180..180;
        -572.3, 163.941, 0,     0,     0,    -360..360;
        0,      115.7,   90,    0,     _,    -360..360;
        0,      92.2,    -90,   0,     _,    -360..360;
    }
}

calib_macros::robot! {
    /// Franka Emika Panda, arm only (7 joints, no hand).
    ///
    /// Source: Franka's published Craig (modified DH) table (m, rad): `d1 = 0.333`,
    /// `d3 = 0.316`, `a3 = 0.0825`, `a4 = -0.0825`, `d5 = 0.384`, `a6 = 0.088`,
    /// `alpha = (0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2)`, and the flange `d = 0.107` along
    /// axis 7, here in mm and rad (exact pi/2). The flange offset lies on axis 7, so it is
    /// folded into `d7 = 107` and the last frame is the flange `panda_link8` itself (no tool
    /// offset); base frame `panda_link0`.
    ///
    /// Joint limits (rad), Franka's datasheet: `[-2.8973, 2.8973]`, `[-1.7628, 1.7628]`,
    /// `[-2.8973, 2.8973]`, `[-3.0718, -0.0698]`, `[-2.8973, 2.8973]`, `[-0.0175, 3.7525]`,
    /// `[-2.8973, 2.8973]`. No two consecutive axes are parallel: no beta.
    pub struct Panda;
    units: mm, rad;
    beta: hayati;
    table {
        a,     d,   alpha,               theta, range;
        0,     333, 0,                   0,     -2.8973..2.8973;
        0,     0,   -1.5707963267948966, 0,     -1.7628..1.7628;
        0,     316, 1.5707963267948966,  0,     -2.8973..2.8973;
        82.5,  0,   1.5707963267948966,  0,     -3.0718..-0.0698;
        -82.5, 384, -1.5707963267948966, 0,     -2.8973..2.8973;
        0,     0,   1.5707963267948966,  0,     -0.0175..3.7525;
        88,    107, 1.5707963267948966,  0,     -2.8973..2.8973;
    }
}

calib_macros::robot! {
    /// KUKA LBR iiwa 14 R820 (7 joints).
    ///
    /// Source: KUKA's published dimensions of the LBR iiwa 14 R820 (mm): base to axis 2
    /// `360`, axis 2 to axis 4 `420`, axis 4 to axis 6 `400`, axis 6 to the flange `126`; all
    /// link offsets `a = 0`; consecutive axes perpendicular, written as Craig MDH with
    /// `alpha = (0, -90, 90, 90, -90, -90, 90)` deg (the axis senses of the Drake/ROS
    /// description `iiwa_description`). Base frame `iiwa_link_0`, tip the flange
    /// (`iiwa_link_ee_kuka`, 126 mm beyond axis 6 on axis 7, same orientation as `iiwa_link_7`),
    /// no tool offset.
    ///
    /// Joint limits (deg), KUKA's: +-170, +-120, +-170, +-120, +-170, +-120, +-175. No beta.
    pub struct Iiwa14;
    units: mm, deg;
    beta: hayati;
    table {
        a, d,   alpha, theta, range;
        0, 360, 0,     0,     -170..170;
        0, 0,   -90,   0,     -120..120;
        0, 420, 90,    0,     -170..170;
        0, 0,   90,    0,     -120..120;
        0, 400, -90,   0,     -170..170;
        0, 0,   -90,   0,     -120..120;
        0, 126, 90,    0,     -175..175;
    }
}
