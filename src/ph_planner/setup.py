from setuptools import setup

package_name = 'ph_planner'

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
    description='Curvature-bounded Pythagorean-Hodograph quintic path planner.',
    license='Apache-2.0',
    extras_require={'test': ['pytest', 'hypothesis']},
    entry_points={
        'console_scripts': [
            'ph_planner_node = ph_planner.planner_node:main',
            'ph-plan = ph_planner.cli:main'
        ],
    },
)
