from setuptools import setup

package_name = 'uav_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='UAV guidance maintainers',
    maintainer_email='uav-guidance@example.com',
    description='Mission orchestrator, bag and topic tools for the UAV guidance stack.',
    license='Apache-2.0',
    extras_require={'test': ['pytest', 'hypothesis']},
    entry_points={
        'console_scripts': [
            'uav-mission = uav_bringup.mission_cli:main',
            'uav-bag = uav_bringup.bag:main',
            'uav-topic = uav_bringup.topic:main',
            'uav-param = uav_bringup.node_tools:param_main',
            'uav-node = uav_bringup.node_tools:node_main',
            'uav-view = uav_bringup.view:main',
            'uav-container = uav_bringup.container:main',

        ],
    },
)
