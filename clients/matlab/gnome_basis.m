function basis = gnome_basis(component, score)
%GNOME_BASIS  Polynomial basis of one component's scores, as gnome.Model does.
%
%   BASIS = GNOME_BASIS(COMPONENT, SCORE), for one element COMPONENT of a
%   model's components (see GNOME_LOAD) and a column SCORE of n_frames scores,
%   is the n_frames x (degree + 1) matrix [1, z, z^2, ..., z^degree] with the
%   standardised score z = (SCORE - score_mean) / score_std.
%
%   Beyond the training range [score_min, score_max] the powers from 2 up are
%   taken at the nearer end of the range while z itself goes on, so beyond its
%   range a component continues linearly (a linear model is unchanged, and so
%   is every score inside the range).
%
%   GNOME_ENCODE and GNOME_DECODE call it; it is rarely needed on its own.
%
%   See also GNOME_ENCODE, GNOME_DECODE.

  score = double(score(:));
  z = (score - component.score_mean) / component.score_std;
  low = (component.score_min - component.score_mean) / component.score_std;
  high = (component.score_max - component.score_mean) / component.score_std;
  held = z;
  held(z < low) = low;     % comparisons, not min/max, so a NaN stays NaN
  held(z > high) = high;
  % Powers as running products, the order in which numpy.vander forms them.
  basis = cumprod([ones(numel(z), 1), repmat(held, 1, component.degree)], 2);
  basis(:, 2) = z;
end
