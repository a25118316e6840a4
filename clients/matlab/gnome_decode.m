function X = gnome_decode(model, scores)
%GNOME_DECODE  Frames from component scores under a gnoME model (gnome.Model.inverse_transform).
%
%   X = GNOME_DECODE(MODEL, SCORES) reconstructs the n_frames x n_vars frames
%   (mm, in the model's head frame) from SCORES, n_frames x k with k at most the
%   number of components: the first k components are used, so
%   GNOME_DECODE(MODEL, SCORES(:, 1:k)) is the model truncated to k components.
%   MODEL is a struct from GNOME_LOAD or the name of a model file.
%
%     X = mean + sum over k of GNOME_BASIS(component_k, SCORES(:, k)) * coefficients_k
%
%   Beyond a component's training range the higher powers are held, so the
%   component continues linearly (see GNOME_BASIS).  Column (m - 1) * n_dims + a
%   of X holds axis a of marker m; as an n_frames x n_markers x n_dims array:
%     coords = permute(reshape(X, size(X, 1), model.n_dims, []), [1 3 2]);
%   A row of SCORES with a NaN or infinite value gives a NaN frame.
%
%   Example: the jaw component alone, from -2 to +2 training standard deviations
%     model = gnome_load('gnome.json');
%     jaw = model.components(1);
%     X = gnome_decode(model, jaw.score_mean + jaw.score_std * (-2:0.5:2)');
%
%   See also GNOME_LOAD, GNOME_ENCODE, GNOME_BASIS.

  if ischar(model) || isstring(model)
    model = gnome_load(model);
  end
  if ~isnumeric(scores) || ~isreal(scores) || ndims(scores) ~= 2
    error('gnome:decode:scores', ...
          'gnome_decode: scores must be a real numeric matrix n_frames x k, got a %s of size %s', ...
          class(scores), mat2str(size(scores)));
  end
  n_used = size(scores, 2);
  if n_used > numel(model.components)
    error('gnome:decode:columns', 'gnome_decode: scores has %d columns, the model has %d components', ...
          n_used, numel(model.components));
  end
  scores = double(scores);
  X = repmat(model.mean, size(scores, 1), 1);
  for k = 1:n_used
    X = X + gnome_basis(model.components(k), scores(:, k)) * model.components(k).coefficients;
  end
  X(any(~isfinite(scores), 2), :) = NaN;
end
