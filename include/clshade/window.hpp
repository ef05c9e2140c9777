// clshade/window.hpp - a rectangle of pixels in a frame, OpenEXR's data and display windows.
#pragma once

namespace clshade {

/// Pixels x in [x, x + width), y in [y, y + height), y down. The origin may be negative
/// (a renderer's overscan or a crop). An image's data window is where its pixels lie;
/// its display window is the frame a compositor lines it up in.
struct Window {
    int x = 0;
    int y = 0;
    int width = 0;
    int height = 0;

    bool empty() const { return width <= 0 || height <= 0; }
    friend bool operator==(const Window& a, const Window& b) {
        return a.x == b.x && a.y == b.y && a.width == b.width && a.height == b.height;
    }
    friend bool operator!=(const Window& a, const Window& b) { return !(a == b); }
};

} // namespace clshade
