#!/usr/bin/python3
"""Writes tracks/park_loop.gpx, the example GPX path of scenarios/gpx_loop.yaml.

A loop of a rounded rectangle (160 m x 90 m, corner radius 25 m, driven
counter-clockwise from the middle of its south side) sampled every ~4 m, each
point moved by a deterministic "GPS noise" of up to 0.3 m, and mapped to
WGS-84 latitude/longitude with its centre at (48.1500 N, 11.5800 E) by the exact inverse of
the reader's map (ENU -> ECEF -> geodetic, iterated). The last point lies one
spacing before the first: the ends meet, so the path is closed.

    scripts/make_gpx_example.py > tracks/park_loop.gpx
"""
import math

A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)
LAT0, LON0 = math.radians(48.15), math.radians(11.58)


def to_latlon(east, north):
    n0 = A / math.sqrt(1 - E2 * math.sin(LAT0) ** 2)
    x0 = n0 * math.cos(LAT0) * math.cos(LON0)
    y0 = n0 * math.cos(LAT0) * math.sin(LON0)
    z0 = n0 * (1 - E2) * math.sin(LAT0)
    x = x0 - math.sin(LON0) * east - math.sin(LAT0) * math.cos(LON0) * north
    y = y0 + math.cos(LON0) * east - math.sin(LAT0) * math.sin(LON0) * north
    z = z0 + math.cos(LAT0) * north
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1 - E2))
    for _ in range(10):
        n = A / math.sqrt(1 - E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1 - E2 * n / (n + h)))
    return math.degrees(lat), math.degrees(math.atan2(y, x))


def loop(width=160.0, height=90.0, radius=25.0, spacing=4.0):
    """Points of the rounded rectangle from the middle of its south side."""
    sx, sy = width / 2 - radius, height / 2 - radius  # straight half-lengths
    pieces = []  # (length, point at arc length u within the piece)
    for k in range(4):  # south, east, north, west sides, each then a corner
        c, s = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
        half = sx if k % 2 == 0 else sy
        other = sy if k % 2 == 0 else sx
        # side k in its own frame: from (-half, -other - radius) along +x
        start = -half if k else 0.0
        pieces.append((half - start, lambda u, k=k, start=start, half=half, other=other, c=c, s=s:
                       rot(start + u, -other - radius, c, s)))
        pieces.append((radius * math.pi / 2, lambda u, half=half, other=other, c=c, s=s:
                       rot(half + radius * math.sin(u / radius),
                           -other - radius * math.cos(u / radius), c, s)))
    pieces.append((sx, lambda u: (-sx + u, -sy - radius)))  # back along the south side
    total = sum(length for length, _ in pieces)
    n = round(total / spacing)
    points, u_piece, i = [], 0.0, 0
    for j in range(n):
        u = j * total / n
        while u > u_piece + pieces[i][0]:
            u_piece += pieces[i][0]
            i += 1
        points.append(pieces[i][1](u - u_piece))
    return points


def rot(x, y, c, s):
    return c * x - s * y, s * x + c * y


def main():
    print('<?xml version="1.0" encoding="UTF-8"?>')
    print('<gpx version="1.1" creator="fmpc scripts/make_gpx_example.py">')
    print(' <trk><name>park loop (synthetic)</name><trkseg>')
    for j, (x, y) in enumerate(loop()):
        e = 0.3 * math.sin(1.7 * j) * math.cos(0.61 * j)  # deterministic noise, |e| <= 0.3 m
        lat, lon = to_latlon(x + e, y + 0.5 * e)  # (LAT0, LON0): the centre
        print(f'  <trkpt lat="{lat:.8f}" lon="{lon:.8f}"/>')
    print(' </trkseg></trk>')
    print('</gpx>')


main()
