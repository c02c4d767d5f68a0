#!/usr/bin/python3
"""Which of the social model's neighbour slots holds a car that is about to cut in.

Reads a data set of `safelane generate-dataset` (its tracks/*.csv, NGSIM format at 10 Hz) and,
for every lane change (the first frame in a new lane, which the changer then keeps for 1 s) and
every vehicle V of the new lane that the changer enters at most 100 m ahead of (the cut-ins of
`safelane evaluate --subset interacting`), looks at each 5 Hz present in the 5 s before the
crossing: where was the changer relative to V? Ahead of V in an adjacent lane within 100 m, it
is counted by its rank among that lane's cars ahead of V (0: the nearest, the slot
`left_leader` / `right_leader`; 1: the second-nearest, `left_second_leader` /
`right_second_leader`); behind V within 50 m, as the follower slot or hidden by a nearer car;
otherwise out of range, not in an adjacent lane or already in V's lane (docs/prediction.md,
"Why the neighbours helped so little").

    /usr/bin/python3 scripts/cutin_visibility.py data/sim [--lane-width 3.66]

Lanes are numbered from local_x as the data set's README states (lane k between (k - 1) and k
lane widths); positions are the front centres of the format, as the slots' dx. This is an
approximation of the C++ definitions, not a replacement: the presents are every 0.2 s before
each crossing rather than the windows' own grid, and a vehicle off the road counts in the
nearest lane (`InteractingWindow` in evaluation.hpp and `NeighbourFeatures` in
neighbour_grid.hpp are the definitions the model and `evaluate` use).
"""
import argparse
import collections
import glob
import os

import numpy as np
import pandas as pd

AHEAD_M = 100.0  # NeighbourGridOptions::ahead_m
BEHIND_M = 50.0  # NeighbourGridOptions::behind_m
DWELL_FRAMES = 10  # 1 s at 10 Hz in the new lane (the protocol's dwell)
LOOKBACK_FRAMES = 50  # the 5 s horizon
PRESENT_EVERY = 2  # 5 Hz presents


def load(root, lane_width_m, lanes):
    files = sorted(glob.glob(os.path.join(root, "tracks", "*.csv")))
    if not files:
        raise SystemExit(f"{root}: no tracks/*.csv")
    columns = {"Vehicle_ID": "id", "Frame_ID": "frame", "local_x(m)": "lat", "local_y(m)": "lon"}
    df = pd.concat([pd.read_csv(f, usecols=list(columns)) for f in files]).rename(columns=columns)
    df["lane"] = np.clip((df.lat // lane_width_m).astype(int) + 1, 1, lanes)
    return df


def classify(df):
    by_frame = {f: g for f, g in df.groupby("frame")}
    where = {(r.id, r.frame): (r.lon, r.lane) for r in df.itertuples()}
    counts = collections.Counter()
    for changer, track in df.groupby("id"):
        track = track.sort_values("frame")
        lanes, frames, lon = track.lane.values, track.frame.values, track.lon.values
        for i in range(1, len(track)):
            if lanes[i] == lanes[i - 1] or (lanes[i:i + DWELL_FRAMES] != lanes[i]).any():
                continue
            crossing = by_frame[frames[i]]
            behind = crossing[(crossing.lane == lanes[i]) & (crossing.id != changer)]
            behind = behind[(lon[i] - behind.lon > 0) & (lon[i] - behind.lon <= AHEAD_M)]
            for v in behind.id:
                for present in range(frames[i] - LOOKBACK_FRAMES, frames[i], PRESENT_EVERY):
                    if (v, present) not in where or (changer, present) not in where:
                        continue
                    counts[category(by_frame[present], where, v, changer, present)] += 1
    return counts


def category(frame, where, v, changer, present):
    x_v, lane_v = where[(v, present)]
    x_c, lane_c = where[(changer, present)]
    if lane_c == lane_v:
        return "already in the lane"
    if abs(lane_c - lane_v) != 1:
        return "not in an adjacent lane"
    dx = x_c - x_v
    others = frame[(frame.lane == lane_c) & (frame.id != changer)].lon - x_v
    if 0.0 < dx <= AHEAD_M:
        rank = int(((others > 0.0) & (others < dx)).sum())
        return f"ahead, rank {rank}" if rank < 3 else "ahead, rank 3 or more"
    if -BEHIND_M <= dx <= 0.0:
        return "behind, the follower" if not ((others <= 0.0) & (others > dx)).any() else "behind, hidden by a nearer car"
    return "out of range"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", help="a data set folder of safelane generate-dataset")
    parser.add_argument("--lane-width", type=float, default=3.66, help="lane width [m] (the data set's README)")
    parser.add_argument("--lanes", type=int, default=5, help="number of lanes")
    args = parser.parse_args()
    counts = classify(load(args.root, args.lane_width, args.lanes))
    total = sum(counts.values())
    print(f"{total} (window, cut-in) pairs")
    for name, n in sorted(counts.items()):
        print(f"{name:32s} {n:7d} {100.0 * n / total:5.1f} %")


if __name__ == "__main__":
    main()
