// clshade/clshade.hpp - the library's public API (the content library clshade::content,
// <clshade/defaults.hpp> and <clshade/figures.hpp>, is not included).
#pragma once
#include <clshade/aligned.hpp>
#include <clshade/batch.hpp>
#include <clshade/camera.hpp>
#include <clshade/engine.hpp>
#include <clshade/error.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/io.hpp>
#include <clshade/image.hpp>
#include <clshade/mesh.hpp>
#include <clshade/reference.hpp>
#include <clshade/render.hpp>
#include <clshade/raster.hpp>
#include <clshade/scene.hpp>
#include <clshade/scene_io.hpp>
#include <clshade/shapes.hpp>
#include <clshade/version.hpp>
