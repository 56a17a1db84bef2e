"""The Pazy wing (Technion; beam model of Riso & Cesnik) for a large-deflection static check.

Data (facts, cited): AePW3 Large Deflection Working Group repository, UM-A2SRL/AePW3-LDWG,
``01_2022_SciTech_Riso_Cesnik``: per-element stiffness of the beam without skin
(``02_Models_Beam/03_Stiffness_Distributions/stiffness_wo_skin.txt``, about the reference axis at
44 % chord, in the strain order of Su & Cesnik: extension, torsion, out-of-plane and in-plane
bending), and the UM/NAST-VLM static aeroelastic sweep at 7 deg without weight
(``07_Static_Aeroelastic/02_Sweeps/static_aeroelastic_aoa7_UM_NAST_VLM_sweep_wo_skin.txt``, tip
vertical displacement in % of the semi-span); geometry (semi-span 0.549843728 m, chord 0.0989 m,
reference axis at 0.44096 chord, 15 elements at the normalized node stations below) as tabulated
for the same model in AeroBeams.jl's Pazy definitions. Riso & Cesnik, AIAA SciTech 2022 and
J. Aircraft 2023.
"""

from __future__ import annotations


import numpy as np

from flexwing_ros.assembly import root_rotation
from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.aeroelastic import AeroelasticModel, ChordwiseLayout
from flexwing_ros.core.beam import BeamSections, StrainBeam

SPAN, CHORD, AXIS = 0.549843728, 0.0989, 0.44096
NODES = np.array([0.0, 0.06956521653730675, 0.13913043671201064, 0.208695655068016, 0.2782608734240213,
                  0.34782609178002666, 0.41739131195473056, 0.4869565303107358, 0.5565217486667412,
                  0.626086968841445, 0.6956521871974504, 0.7652174055534556, 0.8347826239094611,
                  0.9043478440841649, 0.9652173080712125, 1.0])
# K11 K22 K33 K44 K12 K13 K14 K23 K24 K34 per element, root to tip (stiffness_wo_skin.txt)
STIFFNESS = np.array([
    [9851914.16, 7.28013126, 4.59193373, 3318.22631, -0.604162161, -2.39827937, 54386.6231, 0.106725354, 0.016786653, -0.112917634],
    [9665373.71, 7.28013126, 4.44735598, 3274.49917, -0.604162161, -2.69718427, 53579.6828, 0.106725354, 0.016786653, -0.110878041],
    [9645535.81, 7.28013126, 4.42761615, 3279.55678, -0.604162161, -2.03147015, 53232.752, 0.106725354, 0.016786653, -0.113194049],
    [9646901.38, 7.28013126, 4.42434873, 3283.84879, -0.604162161, -2.37368676, 53138.1931, 0.106725354, 0.016786653, -0.116841835],
    [9648280.22, 6.44680609, 4.42455633, 3286.6747, -0.242844851, -2.33956497, 53079.7236, -4.76189e-06, 0.004298149, -0.119173695],
    [9649083.8, 6.44680609, 4.42464442, 3288.38562, -0.242844851, -2.31988042, 53043.1528, -4.76189e-06, 0.004298149, -0.120352449],
    [9649500.7, 6.44680609, 4.42465, 3289.23874, -0.242844851, -2.30944531, 53024.6333, -4.76189e-06, 0.004298149, -0.12092338],
    [9649564.66, 6.44680609, 4.42464493, 3289.37122, -0.242844851, -2.30779093, 53022.0042, -4.76189e-06, 0.004298149, -0.121004612],
    [9649297.56, 6.45076354, 4.42464464, 3288.79933, 0.596358415, -2.31497632, 53034.7928, -0.001047135, -0.010080845, -0.120618933],
    [9648617.98, 6.45076354, 4.42460298, 3287.40208, 0.596358415, -2.33200274, 53064.1563, -0.001047135, -0.010080845, -0.119687326],
    [9647480.89, 6.45076354, 4.42441646, 3285.02571, 0.596358415, -2.36074694, 53113.9926, -0.001047135, -0.010080845, -0.117981186],
    [9645703.42, 6.45076354, 4.42583965, 3281.30295, 0.596358415, -2.43794827, 53190.4415, -0.001047135, -0.010080845, -0.115393694],
    [9651937.45, 7.04835928, 4.43874113, 3276.26813, 1.31607952, -2.67633554, 53382.5388, -0.081077133, 0.01049461, -0.112769142],
    [9697635.06, 7.04835928, 4.49851113, 3268.31777, 1.31607952, -2.84056139, 54132.0885, -0.081077133, 0.01049461, -0.114180638],
    [10017667.0, 17.16135, 4.71030765, 3371.07386, 7.59417629, -2.25638237, 54468.8584, -1.40414551, 0.497322141, -0.106233831],
])
#: UM/NAST-VLM, 7 deg, no weight: flow speed (m/s) -> tip vertical displacement (% semi-span).
UM_NAST_VLM_AOA7 = {7.5: 0.837152728, 10.0: 1.49545612, 15.0: 3.40894873, 20.0: 6.16296772, 25.0: 9.81435843,
                    30.0: 14.4009614, 35.0: 19.9050863, 40.0: 26.2109299, 45.0: 33.0823881, 50.0: 40.1892511,
                    55.0: 47.1801831, 60.0: 53.7604896}

#: The same sweep (2023 data, ``03_2023_JA_Riso_Cesnik/04_Static_Aeroelastic/02_Beam/
#: static_aeroelastic_sweep_aoa7_skin0_disp_UVLM.txt``): tip axial displacement, % semi-span.
UM_NAST_TIP_UX_AOA7 = {30.0: -1.18949282, 40.0: -4.00846152, 50.0: -9.76566087, 60.0: -18.4881510}


def pazy_wing(*, alpha_deg: float = 7.0, panels: int = 4, coupling_sign: float = 1.0) -> AeroelasticModel:
    """The beam without skin, clamped, inextensible in shear; ``coupling_sign`` flips K14 (the
    extension-in-plane coupling, whose sign depends on the in-plane bending convention; it changes
    the static tip deflection by < 1e-4 relative). Mass and inertia are placeholders: the sweep is
    static and without weight."""
    n = STIFFNESS.shape[0]
    K = np.zeros((n, 6, 6))
    idx = [0, 3, 4, 5]  # ext, twist, out-of-plane (our kappa2), in-plane (our kappa3)
    pairs = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (3, 3): 3, (0, 1): 4, (0, 2): 5, (0, 3): 6, (1, 2): 7, (1, 3): 8, (2, 3): 9}
    for e in range(n):
        for (a, b), col in pairs.items():
            v = STIFFNESS[e, col] * (coupling_sign if (a, b) == (0, 3) else 1.0)
            K[e, idx[a], idx[b]] = K[e, idx[b], idx[a]] = v
    active = np.zeros((n, 6), bool)
    active[:, idx] = True
    for e in range(n):  # the rigid shears: unit placeholders, not degrees of freedom
        K[e, 1, 1] = K[e, 2, 2] = 1.0
    sec = BeamSections(
        lengths=np.diff(NODES) * SPAN, stiffness=K, mass=np.full(n, 0.1), cg_offset=np.zeros((n, 2)),
        inertia=np.zeros((n, 3, 3)), active=active, root_rotation=root_rotation(alpha_deg),
    )
    # the wing stands on the tunnel wall: its image about the root plane closes the lattice there
    uvlm = UVLMConfig(density=1.225, wake_length_chords=20.0, mirror_root=True, reference_chord=CHORD,
                      reference_area=SPAN * CHORD)
    return AeroelasticModel(StrainBeam(sec), ChordwiseLayout.uniform(CHORD, AXIS, panels), uvlm, np.zeros(3), None, CHORD)
