"""Writes lab.pgm, the small occupancy map of examples/map.mission: 40×30
pixels of 0.1 m, a border wall, an inner wall with a door, and an unmapped
(grey) patch; and lab_wet.pgm, a label image of the same size whose black
pixels are a wet floor. Run from this directory: python3 make_lab.py"""

W, H = 40, 30
FREE, UNKNOWN, OCCUPIED = 254, 205, 0


def value(x, y):
    """Pixel (x, y), y = 0 the top row of the image."""
    if x in (0, W - 1) or y in (0, H - 1):
        return OCCUPIED
    if x == 20 and not 12 <= y < 18:  # the inner wall, a door in the middle
        return OCCUPIED
    if 28 <= x < 34 and 3 <= y < 8:  # not mapped
        return UNKNOWN
    return FREE


with open("lab.pgm", "wb") as f:
    f.write(b"P5\n%d %d\n255\n" % (W, H))
    f.write(bytes(value(x, y) for y in range(H) for x in range(W)))


def wet(x, y):
    """Pixel (x, y) of the label image: black on the wet patch."""
    return 0 if 4 <= x < 10 and 12 <= y < 20 else 255


with open("lab_wet.pgm", "wb") as f:
    f.write(b"P5\n%d %d\n255\n" % (W, H))
    f.write(bytes(wet(x, y) for y in range(H) for x in range(W)))
