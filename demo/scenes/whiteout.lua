-- The showcase's second shot: the camera drifts right and the fog thickens over the shot.
function update(t)
  return {
    camera_position = { -1.0 + 0.25 * t, 0.5, 3.6 },
    camera_target = { 0.2, 0.1, 0.0 },
    fog_density = 0.02 + 0.02 * t,
  }
end
