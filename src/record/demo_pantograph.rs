//! The demo's pantograph drawn at each step, in the train's frame: a single-arm pantograph
//! whose knee is found from its two arm lengths, and its bow. Pure geometry (no Rerun): the
//! logger draws it every step, the demo scene places its base on the car roof.

/// Car roof above rail (m), and the car body's extent in the train frame.
pub(super) const ROOF_Z_M: f32 = 3.9;
/// Pantograph arms (m): hinge on the roof frame, lower and upper arm lengths.
pub(super) const HINGE: [f32; 2] = [-0.35, ROOF_Z_M + 0.28];
pub(super) const LOWER_ARM_M: f32 = 1.85;
pub(super) const UPPER_ARM_M: f32 = 2.05;
/// Half width of the bow's collector strip and of the bow with its horns (m).
pub(super) const BOW_HALF_M: f32 = 0.8;
pub(super) const HORN_HALF_M: f32 = 1.0;

/// The pantograph's arms and bow in the train frame for a head whose top is drawn at
/// `head_z` (m above rail): a hinge on the roof frame, the knee found from the two arm
/// lengths (it folds behind, as a single-arm pantograph's does), the bow across the track
/// with its horns, two collector strips.
pub(super) fn pantograph_strips(head_z: f32) -> DemoPantograph {
    let top = [0.0f32, head_z - 0.12];
    let (dx, dz) = (top[0] - HINGE[0], top[1] - HINGE[1]);
    let d = (dx * dx + dz * dz).sqrt().clamp(
        (UPPER_ARM_M - LOWER_ARM_M).abs() + 1e-3,
        LOWER_ARM_M + UPPER_ARM_M - 1e-3,
    );
    let (ux, uz) = (dx / d.max(1e-6), dz / d.max(1e-6));
    let a = (LOWER_ARM_M * LOWER_ARM_M - UPPER_ARM_M * UPPER_ARM_M + d * d) / (2.0 * d);
    let h = (LOWER_ARM_M * LOWER_ARM_M - a * a).max(0.0).sqrt();
    // the knee: off the hinge–head line on its rear, upper side
    let knee = [HINGE[0] + a * ux - h * uz, HINGE[1] + a * uz + h * ux];
    let arm = [
        [HINGE[0], 0.0, HINGE[1]],
        [knee[0], 0.0, knee[1]],
        [top[0], 0.0, top[1]],
    ];
    let bow = |x: f32| {
        [
            [x, HORN_HALF_M, head_z - 0.22],
            [x, BOW_HALF_M + 0.05, head_z - 0.02],
            [x, -BOW_HALF_M - 0.05, head_z - 0.02],
            [x, -HORN_HALF_M, head_z - 0.22],
        ]
    };
    let support = [
        [0.0, 0.55, head_z - 0.04],
        [top[0], 0.0, top[1]],
        [0.0, -0.55, head_z - 0.04],
    ];
    DemoPantograph {
        arm,
        bows: [bow(0.14), bow(-0.14)],
        support,
    }
}

/// The demo pantograph's strips at one step, in the train's frame (arrays: no allocation a
/// step).
pub(super) struct DemoPantograph {
    /// Hinge, knee, head: the lower and upper arm.
    pub(super) arm: [[f32; 3]; 3],
    /// The two bows (front, rear), horn to horn.
    pub(super) bows: [[[f32; 3]; 4]; 2],
    /// The head's support: a V across the track, from the head's two sides to the arm's top.
    pub(super) support: [[f32; 3]; 3],
}

impl DemoPantograph {
    /// The four strips in the order they are logged: arm, front bow, rear bow, support.
    pub(super) fn strips(&self) -> [&[[f32; 3]]; 4] {
        [&self.arm, &self.bows[0], &self.bows[1], &self.support]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arms keep their lengths whatever the head height, and the knee folds behind.
    #[test]
    fn arms_keep_their_lengths() {
        for head_z in [4.9f32, 5.3, 6.0, 7.0] {
            let arm = pantograph_strips(head_z).arm;
            let len =
                |a: [f32; 3], b: [f32; 3]| ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!((len(arm[0], arm[1]) - LOWER_ARM_M).abs() < 1e-4, "{head_z}");
            assert!((len(arm[1], arm[2]) - UPPER_ARM_M).abs() < 1e-4, "{head_z}");
            assert!(arm[1][0] < arm[0][0], "knee behind the hinge at {head_z}");
        }
    }
}
