"""Accuracy figures of the laser pipeline on the twin (the numbers quoted in docs/laser-perception.md).

Run: ``.venv/bin/python tests/perception/laser/laser_figures.py``. Same scenes and scoring as the
tests (``laser_scenes``), default :class:`LaserConfig`, plus the thesis' leg centre (eq. 3.13 at
the minimum) for comparison.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import laser_scenes as S

from safecobot.perception.laser import LaserConfig, LaserPipeline
from safecobot.sim import ScannerConfig


def _pipe(scene, cfg=LaserConfig()):
    return LaserPipeline(scene.scanner.angles, cfg, scanner_in_base=scene.pose)


def main() -> None:
    rows = []
    for name, make in (
        [(f"standing {d:g} m", lambda d=d: S.standing(d)) for d in (1.0, 2.0, 3.0)]
        + [(f"walking 1 m/s at {d:g} m", lambda d=d: S.walking(d)) for d in (1.0, 2.0, 3.0)]
        + [
            ("walking at 2.5 m, 10 % dropout", lambda: S.walking(2.5, cfg=ScannerConfig(dropout=0.1))),
            ("radial walk + side-on stand (leg hidden)", S.radial_with_occlusion),
        ]
    ):
        scene, frames = make()
        for label, cfg in (
            ("silhouette (default)", LaserConfig()),
            ("eq. 3.13 minimum", LaserConfig(leg_centre="minimum")),
        ):
            sc, _ = S.score(_pipe(scene, cfg), frames)
            hidden = sum(int(f.legs_hit[0].min() < 3) for f in frames)
            rows.append(
                (name, label, sc.n_scans, sc.rate, sc.rate_after_start, sc.rms, sc.errors.max(), len(sc.ids), hidden)
            )
    print(f"{'scene':42s} {'leg centre':22s} scans  rate  rate>=3rd  RMS[cm]  max[cm] ids hidden")
    for r in rows:
        print(
            f"{r[0]:42s} {r[1]:22s} {r[2]:5d} {r[3]:5.3f} {r[4]:9.3f} {r[5] * 100:8.2f} {r[6] * 100:8.2f}"
            f" {r[7]:3d} {r[8]:5d}"
        )
    scene, frames = S.two_people()
    for who in (0, 1):
        sc, _ = S.score(_pipe(scene), frames, who=who)
        print(
            f"two people, person {who}: rate {sc.rate:.3f}, RMS {sc.rms * 100:.2f} cm,"
            f" max {sc.errors.max() * 100:.2f} cm, ids {sorted(sc.ids)}, false {sc.false_people}"
        )
    empty = S.empty_scans(30, obstacles=S.FURNITURE)
    scene = S.build((), (), obstacles=S.FURNITURE, scan_seed=3)
    frames = scene.frames(10.0)
    for use in (False, True):
        pipe = _pipe(scene)
        if use:
            pipe.learn_background(empty)
        dets = [pipe.process(f.scan.ranges, f.t) for f in frames]
        ids = sorted({p.track_id for d in dets for p in d.people})
        print(
            f"furniture, nobody, background {'learned' if use else 'none   '}: {len(frames)} scans,"
            f" {sum(len(d.people) for d in dets)} people reported, ids {ids}"
        )


if __name__ == "__main__":
    main()
