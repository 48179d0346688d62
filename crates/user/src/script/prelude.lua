-- ScriptStrategy's vector helpers. Vectors are {x, y}; a pose {x, y, θ} or a twist
-- {vx, vy, ω} works too (only its first two numbers are read). Each returns a new vector.
-- A bad argument is reported at the caller's line (error level 3), not here.
local type, sqrt, cos, sin, error = type, math.sqrt, math.cos, math.sin, error

local function v(a, fn, n)
  if type(a) ~= "table" or type(a[1]) ~= "number" or type(a[2]) ~= "number" then
    error(fn .. ": argument " .. n .. " is not a vector {x, y} but " .. type(a), 3)
  end
end

local function k(x, fn, n)
  if type(x) ~= "number" then
    error(fn .. ": argument " .. n .. " is not a number but " .. type(x), 3)
  end
end

function add(a, b) v(a, "add", 1) v(b, "add", 2) return {a[1] + b[1], a[2] + b[2]} end
function sub(a, b) v(a, "sub", 1) v(b, "sub", 2) return {a[1] - b[1], a[2] - b[2]} end
function scale(a, s) v(a, "scale", 1) k(s, "scale", 2) return {a[1] * s, a[2] * s} end
function norm(a) v(a, "norm", 1) return sqrt(a[1] * a[1] + a[2] * a[2]) end
function distance(a, b)
  v(a, "distance", 1) v(b, "distance", 2)
  local dx, dy = a[1] - b[1], a[2] - b[2]
  return sqrt(dx * dx + dy * dy)
end
-- The unit vector along a; the zero vector stays zero.
function normalize(a)
  v(a, "normalize", 1)
  local n = sqrt(a[1] * a[1] + a[2] * a[2])
  if n == 0 then return {0.0, 0.0} end
  return {a[1] / n, a[2] / n}
end
-- a rotated by t radians counter-clockwise.
function rotate(a, t)
  v(a, "rotate", 1) k(t, "rotate", 2)
  local c, s = cos(t), sin(t)
  return {c * a[1] - s * a[2], s * a[1] + c * a[2]}
end
