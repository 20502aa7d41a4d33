"""The services every learning node offers, written once.

    for service in model_services(self, 'learning', self.model.save, model_dir, self._on_reset):
        self.own(service)

makes ``~/set_learning`` (std_srvs/SetBool, :func:`learning_service`), ``~/save_model``
(std_srvs/Trigger, :func:`save_service`) and ``~/reset`` (std_srvs/Trigger, the node's own
handler).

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
        return succeeded(node, response, f'saved into {target}', 'Model saved')
    return handler


def model_services(node, learning_param: str, save: Callable[[str], None], default_dir: str,
                   on_reset) -> list:
    """The node's ``~/set_learning``, ``~/save_model`` and ``~/reset`` services (a list, for
    a lifecycle node to own and destroy on cleanup)."""
    from std_srvs.srv import SetBool, Trigger
    return [node.create_service(SetBool, '~/set_learning', learning_service(node, learning_param)),
            node.create_service(Trigger, '~/save_model', save_service(node, save, default_dir)),
            node.create_service(Trigger, '~/reset', on_reset)]


def succeeded(node, response, message: str, log_prefix: str = ''):
    """``response`` answered as successful with ``message``, logged at info (as
    ``log_prefix: message.`` when a prefix is given)."""
    response.success = True
    response.message = message
    text = f'{log_prefix}: {message}' if log_prefix else message[:1].upper() + message[1:]
    node.get_logger().info(text + '.')
    return response
