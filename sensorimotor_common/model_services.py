"""The services every learning node offers, written once.

    self.create_service(SetBool, '~/set_learning', learning_service(self, 'learning'))
    self.create_service(Trigger, '~/save_model',
                        save_service(self, lambda path: self.model.save(path), model_dir))

``~/set_learning`` sets the node's learning parameter (so the parameter callback stays the one
place that switches learning); ``~/save_model`` saves into the ``save_dir`` parameter, or the
model directory when it is empty, and answers with a clear message when the save fails (the
model's own save is atomic, so a failed save leaves the previous files whole).
"""
from __future__ import annotations

from typing import Callable


def learning_service(node, param_name: str):
    """A std_srvs/SetBool handler that sets the bool parameter ``param_name`` of ``node``."""
    from rclpy.parameter import Parameter

    def handler(request, response):
        result = node.set_parameters([Parameter(param_name, value=bool(request.data))])[0]
        response.success = bool(result.successful)
        on = bool(node.get_parameter(param_name).value)
        response.message = f'learning {"on" if on else "off"}'
        return response
    return handler


def save_service(node, save: Callable[[str], None], default_dir: str):
    """A std_srvs/Trigger handler that calls ``save(target)`` and reports how it went."""
    def handler(request, response):
        target = node.get_parameter('save_dir').value or default_dir
        try:
            save(target)
        except (OSError, ValueError) as exc:
            response.success = False
            response.message = f'cannot save the model into {target}: {exc}'
            node.get_logger().error(response.message)
            return response
        response.success = True
        response.message = f'saved into {target}'
        node.get_logger().info(f'Model saved: {response.message}.')
        return response
    return handler
