from setuptools import setup

package_name = 'uav_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    package_data={package_name: ['fastdds_profiles.xml', 'fastdds_profiles_any.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='UAV guidance maintainers',
    maintainer_email='uav-guidance@example.com',
    description='Topic names, QoS, environment and message converters shared by the UAV nodes.',
    license='Apache-2.0',
    extras_require={'test': ['pytest', 'hypothesis']},
    entry_points={
        'console_scripts': [

        ],
    },
)
