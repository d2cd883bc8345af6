#!/usr/bin/env python3
"""A plain Python tracker, the reference for `glidelab track`'s speed (benches/track_vs_decode.sh).

usage: track_mog2.py VIDEO OUT.csv

OpenCV's MOG2 background subtractor on the grey frames, a 3x3 opening, the largest connected
region's centroid and area per frame, one CSV row per frame: what a lab's first script would do.
It does less than glidelab (no lens model, no pitch, no quality flags, no gain correction).
Needs opencv-python (pip install opencv-python-headless).
"""
import csv
import sys

import cv2


def main():
    video, out = sys.argv[1:3]
    cap = cv2.VideoCapture(video)
    mog = cv2.createBackgroundSubtractorMOG2(history=500, varThreshold=16, detectShadows=False)
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))
    rows, n = [], 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        mask = cv2.morphologyEx(mog.apply(grey), cv2.MORPH_OPEN, kernel)
        count, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
        if count > 1:
            k = 1 + int(stats[1:, cv2.CC_STAT_AREA].argmax())
            rows.append([n, centroids[k][0], centroids[k][1], stats[k, cv2.CC_STAT_AREA]])
        else:
            rows.append([n, "", "", ""])
        n += 1
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "u_px", "v_px", "area_px"])
        w.writerows(rows)
    print(f"{n} frames tracked into {out}")


if __name__ == "__main__":
    main()
